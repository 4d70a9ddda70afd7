// The input gate (include/ulna/control/input_gate.hpp): one verdict, one count and one
// staleness rule for every operator channel. The three channels' own checks (a tracker's, a
// glove's, the head's) fed the same story — a NaN, a stalled device, a lone spike, a jump that
// holds — give the same verdicts and the same counts.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <tuple>
#include <vector>

#include "ulna/arm_kinematics.hpp"
#include "ulna/control/input_check.hpp"
#include "ulna/control/input_gate.hpp"
#include "ulna/control/neck.hpp"

namespace {

using namespace ulna;
using namespace ulna::control;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

TEST(InputGate, CountsEachVerdictOnce) {
  InputCounts c;
  for (InputVerdict v : {InputVerdict::kAccepted, InputVerdict::kInvalid, InputVerdict::kOutside, InputVerdict::kFrozen,
                         InputVerdict::kJump, InputVerdict::kReanchored}) {
    EXPECT_EQ(c.count(v), v);
  }
  EXPECT_EQ(c.samples, 6);
  EXPECT_EQ(c.invalid, 1);
  EXPECT_EQ(c.outside, 1);
  EXPECT_EQ(c.frozen, 1);
  EXPECT_EQ(c.jumps, 2) << "a re-anchoring sample is one of the jumps";
  EXPECT_EQ(c.reanchors, 1);
  EXPECT_EQ(c.rejected, 4) << "invalid + outside + jumps; a frozen sample is nothing new, not rejected";
  EXPECT_TRUE(accepted(InputVerdict::kAccepted));
  EXPECT_TRUE(accepted(InputVerdict::kReanchored));
  EXPECT_FALSE(accepted(InputVerdict::kJump));
}

TEST(InputGate, AJumpIsConfirmedByConsecutiveConsistentSamplesOnly) {
  JumpConfirm j;
  EXPECT_FALSE(j.pending());
  EXPECT_FALSE(j.confirmed(false, 3));
  EXPECT_FALSE(j.confirmed(j.pending(), 3));
  EXPECT_FALSE(j.confirmed(false, 3)) << "a sample far from the candidate starts the count again";
  EXPECT_EQ(j.count, 1);
  EXPECT_FALSE(j.confirmed(true, 3));
  EXPECT_TRUE(j.confirmed(true, 3));
  j.clear();
  EXPECT_FALSE(j.pending());
}

TEST(InputGate, StalenessIsCountedOnItsEdge) {
  InputCounts c;
  bool stale = false;
  EXPECT_FALSE(update_stale(stale, false, 10.0, 0.05, c)) << "a channel that never had a sample is not stale";
  EXPECT_FALSE(update_stale(stale, true, 0.04, 0.05, c));
  EXPECT_TRUE(update_stale(stale, true, 0.06, 0.05, c));
  EXPECT_TRUE(update_stale(stale, true, 0.50, 0.05, c));
  EXPECT_EQ(c.dropouts, 1);
  EXPECT_FALSE(update_stale(stale, true, 0.0, 0.05, c));
  EXPECT_TRUE(update_stale(stale, true, 0.07, 0.05, c));
  EXPECT_EQ(c.dropouts, 2);
}

// The same story on each channel: good, NaN, good, the same time stamp again, a lone spike,
// good, then a jump that five samples hold (re-anchored on the fifth).
struct Story {
  std::vector<InputVerdict> verdicts;
  InputCounts counts;
};

TEST(InputGate, TheThreeChannelsJudgeTheSameStoryAlike) {
  const int confirm = 5;
  // tracker: a right arm's elbow straight out along X, the forearm turned phi about Z from
  // there; the tracker's Z axis points from the wrist back to the elbow
  const ArmParams arm;
  TrackerCheckConfig tc;
  tc.jump_confirm = confirm;
  TrackerTrack tt;
  auto tracker = [&](double t, double dx, bool nan) {
    const double phi = 4 * dx;
    const Eigen::Vector3d d(std::cos(phi), std::sin(phi), 0.0);
    TrackerSample s;
    s.t = t;
    s.X_ST.R = (Eigen::AngleAxisd(phi, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitY()))
                   .toRotationMatrix();
    s.X_ST.p = Eigen::Vector3d(arm.upper_arm, 0.0, 0.0) + arm.forearm * d;
    if (nan) s.X_ST.p.x() = kNaN;
    double dt = 0.0;
    return check_tracker(tc, arm, tt, s, dt);
  };
  GloveCheckConfig gc;
  gc.jump_confirm = confirm;
  GloveTrack gt;
  const std::vector<double> lower(kGloveValues, -1.0), upper(kGloveValues, 2.0);
  auto glove = [&](double t, double dx, bool nan) {
    GloveSample s;
    s.t = t;
    s.wrist_pitch = 0.1 + 4 * dx;
    if (nan) s.wrist_pitch = kNaN;
    return check_glove(gc, lower, upper, gt, s, t);
  };
  NeckConfig nc;
  nc.jump_confirm = confirm;
  HeadTrack ht;
  auto head = [&](double t, double dx, bool nan) {
    HeadSample s;
    s.t = t;
    s.q_CH = Eigen::Quaterniond(Eigen::AngleAxisd(0.1 + 4 * dx, Eigen::Vector3d::UnitZ()));
    if (nan) s.q_CH.w() = kNaN;
    return check_head(nc, ht, s, t);
  };
  auto tell = [&](auto check) {
    Story st;
    // (time [s], offset, NaN), 1 ms apart: the spike and the held jump 1.2 rad away (a forearm
    // turned, a wrist, a head), faster than any operator turns one
    const std::vector<std::tuple<double, double, bool>> story = {{0.000, 0.0, false}, {0.001, 0.0, true},  {0.002, 0.0, false},
                                                                 {0.002, 0.0, false}, {0.003, 0.3, false}, {0.004, 0.0, false},
                                                                 {0.005, 0.3, false}, {0.006, 0.3, false}, {0.007, 0.3, false},
                                                                 {0.008, 0.3, false}, {0.009, 0.3, false}, {0.010, 0.3, false}};
    for (const auto& [t, dx, nan] : story) st.verdicts.push_back(st.counts.count(check(t, dx, nan)));
    return st;
  };
  const Story a = tell(tracker), b = tell(glove), c = tell(head);
  const std::vector<InputVerdict> expected = {InputVerdict::kAccepted, InputVerdict::kInvalid,    InputVerdict::kAccepted,
                                              InputVerdict::kFrozen,   InputVerdict::kJump,       InputVerdict::kAccepted,
                                              InputVerdict::kJump,     InputVerdict::kJump,       InputVerdict::kJump,
                                              InputVerdict::kJump,     InputVerdict::kReanchored, InputVerdict::kAccepted};
  EXPECT_EQ(a.verdicts, expected) << "the tracker";
  EXPECT_EQ(b.verdicts, expected) << "the glove";
  EXPECT_EQ(c.verdicts, expected) << "the head";
  for (const Story* s : {&a, &b, &c}) {
    EXPECT_EQ(s->counts.samples, 12);
    EXPECT_EQ(s->counts.invalid, 1);
    EXPECT_EQ(s->counts.frozen, 1);
    EXPECT_EQ(s->counts.jumps, 6);
    EXPECT_EQ(s->counts.reanchors, 1);
    EXPECT_EQ(s->counts.rejected, 7);
  }
}

}  // namespace

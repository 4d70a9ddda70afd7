// The headset as the operator unit (src/io/xr_input.hpp): WebXR's frames, the one-pose
// mounting calibration and the retargeting of every later frame, against a synthetic operator
// whose true calibration is known (seeded random controllers' mountings, shoulders, headings).
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <thread>
#include <vector>
#include <algorithm>
#include <atomic>
#include <optional>

#include <nlohmann/json.hpp>

#include "io/xr_input.hpp"
#include "teleop/xr_source.hpp"

namespace ulna::io {
namespace {

// WebXR's axes in ulna's W, written out again here: −Z_X forward is +X_W, +X_X right is −Y_W,
// +Y_X up is +Z_W
const Eigen::Matrix3d kA = (Eigen::Matrix3d() << 0, 0, -1, -1, 0, 0, 0, 1, 0).finished();

Eigen::Matrix3d random_rotation(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  return q.normalized().toRotationMatrix();
}
Eigen::Matrix3d rot_z(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix(); }

/// A pose in W as the page would send it (its XR reference space).
nlohmann::json xr_json(const Pose& X_W) {
  const Eigen::Vector3d p = kA.transpose() * X_W.p;
  const Eigen::Quaterniond q(kA.transpose() * X_W.R);
  return {{"p", {p.x(), p.y(), p.z()}}, {"q", {q.x(), q.y(), q.z(), q.w()}}};
}

/// A synthetic operator: the torso C (heading `yaw`, at `p_WC`), the head the offset above it
/// looking along C's x; per arm the shoulder in C, the lengths, and the controller's rotation
/// on the forearm (R_FT), its origin on the forearm axis.
struct Operator {
  double yaw = 0.0;
  Eigen::Vector3d p_WC = Eigen::Vector3d::Zero();
  std::array<Eigen::Vector3d, 2> p_CS;
  std::array<Eigen::Matrix3d, 2> R_FT;
  double upper = 0.29, forearm = 0.25;
  Eigen::Vector3d offset_H = XrOperatorOptions{}.offset_H;

  Pose C() const { return Pose{rot_z(yaw), p_WC}; }
  Pose head(double extra_yaw = 0.0, double pitch = 0.0) const {
    // the headset's own axes (X right, Y up, −Z look) are W's through kA when level, facing +X
    const Eigen::Matrix3d R = rot_z(yaw + extra_yaw) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()).toRotationMatrix() * kA;
    return Pose{R, p_WC - rot_z(yaw) * offset_H};
  }
  /// The controller of arm s with the upper arm along u_C and the forearm frame R_CF (in C).
  Pose tracker(int s, const Eigen::Vector3d& u_C, const Eigen::Matrix3d& R_CF) const {
    const Pose c = C();
    const Eigen::Vector3d elbow_W = c.p + c.R * (p_CS[s] + upper * u_C.normalized());
    const Eigen::Matrix3d R_WF = c.R * R_CF;
    return Pose{R_WF * R_FT[s], elbow_W - forearm * R_WF.col(2)};  // F's z points to the elbow
  }
  /// Arms hanging straight, palms backward: the forearm frame is C's axes.
  Pose hanging(int s) const { return tracker(s, -Eigen::Vector3d::UnitZ(), Eigen::Matrix3d::Identity()); }

  op::OperatorModel truth() const {
    op::OperatorModel m;
    m.torso_reference = true;
    for (int s = 0; s < 2; ++s) {
      auto& a = m.arms[s];
      a.p_CS = p_CS[s];
      a.axis_T = R_FT[s].transpose() * Eigen::Vector3d::UnitZ();
      a.x_T = R_FT[s].transpose() * Eigen::Vector3d::UnitX();
      a.p_TE = forearm * a.axis_T;
      a.upper_arm = upper;
    }
    return m;
  }
};

Operator random_operator(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Operator o;
  o.yaw = 3.0 * u(rng);
  o.p_WC = Eigen::Vector3d(2 * u(rng), 2 * u(rng), 1.3 + 0.1 * u(rng));
  o.p_CS[0] = Eigen::Vector3d(0.02 * u(rng), -0.19 + 0.03 * u(rng), 0.02 * u(rng));
  o.p_CS[1] = Eigen::Vector3d(0.02 * u(rng), 0.19 + 0.03 * u(rng), 0.02 * u(rng));
  o.R_FT = {random_rotation(rng), random_rotation(rng)};
  return o;
}

std::string message(const Operator& o, const Pose& head, const Pose& right, const Pose& left, double t, bool calibrate) {
  nlohmann::json j{{"xr", 1}, {"t", t}, {"head", xr_json(head)}, {"right", xr_json(right)}, {"left", xr_json(left)}};
  if (calibrate) j["calibrate"] = true;
  (void)o;
  return j.dump();
}

TEST(XrInput, WebXrAxesBecomeUlnas) {
  XrPose x;
  x.p = Eigen::Vector3d(0.1, 1.6, -0.5);  // right 0.1, up 1.6, half a metre ahead
  const Pose w = xr_to_world(x);
  EXPECT_NEAR(w.p.x(), 0.5, 1e-15) << "ahead is +X";
  EXPECT_NEAR(w.p.y(), -0.1, 1e-15) << "right is −Y";
  EXPECT_NEAR(w.p.z(), 1.6, 1e-15) << "up is +Z";
  EXPECT_NEAR((w.R * Eigen::Vector3d(0, 0, -1) - Eigen::Vector3d::UnitX()).norm(), 0.0, 1e-15)
      << "a level headset looks along +X";
}

// The headset's orientation in the torso reference (what a robot's neck aims its head by): the
// head's turn from looking ahead at calibration, in ulna's axes, whatever the operator's heading
TEST(XrInput, TheHeadIsItsTurnFromAheadInTheTorsoReference) {
  std::mt19937 rng(31);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  double worst = 0.0;
  for (int trial = 0; trial < 20; ++trial) {
    const Operator o = random_operator(rng);
    XrOperator xr({}, {ArmParams{}, ArmParams{}});
    XrFrame f = *parse_xr_frame(message(o, o.head(), o.hanging(0), o.hanging(1), 0.5, true), nullptr);
    EXPECT_FALSE(xr.read(f, 0.5).have_head) << "before the calibration C has no heading";
    ASSERT_TRUE(xr.calibrate(f, nullptr));
    const XrInputs ahead = xr.read(f, 0.5);
    ASSERT_TRUE(ahead.have_head);
    EXPECT_LT(ahead.head.q_CH.angularDistance(Eigen::Quaterniond::Identity()), 1e-9) << "looking ahead: identity";
    for (int k = 0; k < 10; ++k) {
      // turned left (+Z), nodding down (+Y: X toward −Z), tilted (X)
      const Eigen::Matrix3d R_CH = rot_z(1.2 * u(rng)) *
                                   Eigen::AngleAxisd(0.6 * u(rng), Eigen::Vector3d::UnitY()).toRotationMatrix() *
                                   Eigen::AngleAxisd(0.4 * u(rng), Eigen::Vector3d::UnitX()).toRotationMatrix();
      const Pose head{rot_z(o.yaw) * R_CH * kA, o.head().p};
      f = *parse_xr_frame(message(o, head, o.hanging(0), o.hanging(1), 1.0 + k, false), nullptr);
      const XrInputs in = xr.read(f, 2.0);
      ASSERT_TRUE(in.have_head);
      EXPECT_EQ(in.head.t, 2.0);
      worst = std::max(worst, in.head.q_CH.angularDistance(Eigen::Quaterniond(R_CH)));
    }
  }
  EXPECT_LT(worst, 1e-4) << "the page's 5 decimals";
}

TEST(XrInput, OnePoseCalibrationRecoversTheMountingAndRetargetsAsTheTruth) {
  std::mt19937 rng(2027);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const std::array<ArmParams, 2> robot{ArmParams{}, ArmParams{}};
  for (int trial = 0; trial < 20; ++trial) {
    const Operator o = random_operator(rng);
    XrOperatorOptions opt;
    opt.upper_arm = o.upper;
    opt.forearm = o.forearm;
    XrOperator xr(opt, robot);
    EXPECT_FALSE(xr.calibrated());
    // the calibration pose; the head turned 20° and nodding (where it looks is not the torso's
    // heading... except at calibration, when the operator looks ahead)
    auto cal = parse_xr_frame(message(o, o.head(), o.hanging(0), o.hanging(1), 1.0, true), nullptr);
    ASSERT_TRUE(cal);
    std::string why;
    ASSERT_TRUE(xr.calibrate(*cal, &why)) << why;
    const op::OperatorModel truth = o.truth();
    for (int s = 0; s < 2; ++s) {
      EXPECT_LT((xr.model().arms[s].p_CS - truth.arms[s].p_CS).norm(), 1e-9) << "shoulder " << s;
      EXPECT_LT((xr.model().arms[s].axis_T - truth.arms[s].axis_T).norm(), 1e-9);
      EXPECT_LT((xr.model().arms[s].x_T - truth.arms[s].x_T).norm(), 1e-9);
      EXPECT_LT((xr.model().arms[s].p_TE - truth.arms[s].p_TE).norm(), 1e-9);
    }
    // then any posture, with the head looking around and the operator leaning: the samples are
    // the truth's retargeting with the true torso
    for (int k = 0; k < 50; ++k) {
      Operator moved = o;
      moved.p_WC += Eigen::Vector3d(0.1 * u(rng), 0.1 * u(rng), 0.05 * u(rng));  // a lean, a step
      const Eigen::Vector3d u0(u(rng), u(rng), u(rng)), u1(u(rng), u(rng), u(rng));
      const Eigen::Matrix3d F0 = random_rotation(rng), F1 = random_rotation(rng);
      const Pose t0 = moved.tracker(0, u0, F0), t1 = moved.tracker(1, u1, F1);
      const auto f = parse_xr_frame(message(moved, moved.head(0.6 * u(rng), 0.4 * u(rng)), t0, t1, 2.0 + k, false), nullptr);
      ASSERT_TRUE(f);
      std::array<TrackerSample, 2> out;
      std::array<bool, 2> have;
      xr.samples(*f, 5.0, out, have);
      ASSERT_TRUE(have[0] && have[1]);
      for (int s = 0; s < 2; ++s) {
        const Pose expect = op::retarget(truth, s, robot[s], s == 0 ? t0 : t1, moved.C(), {}).X_ST;
        EXPECT_LT((out[s].X_ST.p - expect.p).norm(), 1e-9) << "trial " << trial << " posture " << k << " arm " << s;
        EXPECT_LT((out[s].X_ST.R - expect.R).norm(), 1e-9);
        EXPECT_EQ(out[s].t, 5.0);
      }
    }
  }
}

TEST(XrInput, CalibrationNeedsBothControllersAndALevelLook) {
  std::mt19937 rng(5);
  const Operator o = random_operator(rng);
  XrOperator xr({}, {ArmParams{}, ArmParams{}});
  nlohmann::json j = nlohmann::json::parse(message(o, o.head(), o.hanging(0), o.hanging(1), 1.0, true));
  j.erase("left");
  auto f = parse_xr_frame(j.dump(), nullptr);
  ASSERT_TRUE(f);
  std::string why;
  EXPECT_FALSE(xr.calibrate(*f, &why));
  EXPECT_NE(why.find("left controller"), std::string::npos) << why;
  f = parse_xr_frame(message(o, o.head(0.0, 1.5), o.hanging(0), o.hanging(1), 1.0, true), nullptr);  // looking at the ceiling
  ASSERT_TRUE(f);
  EXPECT_FALSE(xr.calibrate(*f, &why));
  EXPECT_NE(why.find("look ahead"), std::string::npos) << why;
  EXPECT_FALSE(xr.calibrated());
  std::array<TrackerSample, 2> out;
  std::array<bool, 2> have{true, true};
  xr.samples(*f, 1.0, out, have);
  EXPECT_FALSE(have[0] || have[1]) << "no sample before a calibration";
}

TEST(XrInput, BadMessagesAreRefusedSayingWhy) {
  const std::string head = R"("head": {"p": [0, 1.6, 0], "q": [0, 0, 0, 1]})";
  const std::pair<std::string, std::string> cases[] = {
      {"", "malformed JSON"},
      {"[1, 2]", "JSON object"},
      {R"({"t": 1, )" + head + "}", "\"xr\""},
      {R"({"xr": 2, "t": 1, )" + head + "}", "\"xr\""},
      {R"({"xr": 1, )" + head + "}", "\"t\""},
      {R"({"xr": 1, "t": -1, )" + head + "}", "\"t\""},
      {R"({"xr": 1, "t": 1})", "\"head\""},
      {R"({"xr": 1, "t": 1, "head": {"p": [0, 1], "q": [0, 0, 0, 1]}})", "head: \"p\""},
      {R"({"xr": 1, "t": 1, "head": {"p": [0, 1, 1e300], "q": [0, 0, 0, 1]}})", "100 m"},
      {R"({"xr": 1, "t": 1, "head": {"p": [0, 1, 0], "q": [0, 0, 0, 0]}})", "not a rotation"},
      {R"({"xr": 1, "t": 1, "head": {"p": [0, "a", 0], "q": [0, 0, 0, 1]}})", "non-number"},
      {R"({"xr": 1, "t": 1, )" + head + R"(, "right": {"p": [0, 1, 0]}})", "right: \"q\""},
      {R"({"xr": 1, "t": 1, )" + head + R"(, "calibrate": 1})", "\"calibrate\""},
      {"{\"xr\": 1, \"a\": [[[[[[[1]]]]]]]}", "deep"},
      {"{\"xr\": 1, \"pad\": \"" + std::string(kXrMessageLimit, 'x') + "\"}", "long"},
  };
  for (const auto& [text, says] : cases) {
    std::string error;
    EXPECT_FALSE(parse_xr_frame(text, &error)) << text.substr(0, 80);
    EXPECT_NE(error.find(says), std::string::npos) << text.substr(0, 80) << " -> " << error;
  }
  std::string error;
  const auto ok = parse_xr_frame(R"({"xr": 1, "t": 1.5, )" + head + R"(, "right": null, "calibrate": false})", &error);
  ASSERT_TRUE(ok) << error;
  EXPECT_FALSE(ok->grip[0]) << "a controller not tracked";
  EXPECT_EQ(ok->t_page, 1.5);
}

// The headset's source between the viewer's I/O threads (two, as with io_threads 2) and the
// control loop: every sample of the owning session is delivered or counted as dropped, in order
// per side; a read-only session's and a second control session's are never delivered; the
// loop's side takes no lock (TSan runs this: scripts/sanitize.sh).
TEST(XrSource, TwoIoThreadsAndTheLoop) {
  std::mt19937 rng(9);
  const Operator o = random_operator(rng);
  teleop::XrSource src({}, {ArmParams{}, ArmParams{}},
                       hand::GloveMapper(hand::builtin_layout("webxr-hand"), hand::ulna_hand_map()));
  src.on_message(1, true, message(o, o.head(), o.hanging(0), o.hanging(1), 0.5, true));  // session 1 calibrates: the owner
  ASSERT_TRUE(src.calibrated());
  constexpr int kFrames = 3000;
  std::atomic<bool> done{false};
  std::array<long, 2> got{0, 0};
  long heads = 0;
  std::array<double, 2> last{0.0, 0.0};
  bool in_order = true;
  std::thread loop([&] {
    double t = 0.0;
    while (!done.load()) {
      src.due(
          t += 0.001,
          [&](int side, const TrackerSample& s, std::chrono::steady_clock::time_point, double t_page) {
            in_order = in_order && t_page > last[side] && s.t == t;
            last[side] = t_page;
            ++got[side];
          },
          [&](int, const GloveSample&) { in_order = false; },  // no hands in these frames
          [&](const HeadSample& h) {
            in_order = in_order && h.t == t;
            ++heads;
          });
    }
    src.due(
        t,
        [&](int side, const TrackerSample&, std::chrono::steady_clock::time_point, double t_page) {
          in_order = in_order && t_page > last[side];
          last[side] = t_page;
          ++got[side];
        },
        [&](int, const GloveSample&) { in_order = false; }, [&](const HeadSample&) { ++heads; });
  });
  std::vector<std::string> frames;
  for (int k = 0; k < kFrames; ++k) {
    const double a = 0.3 + 0.2 * std::sin(0.01 * k);
    frames.push_back(message(o, o.head(), o.tracker(0, Eigen::Vector3d(0.3, -0.1, -1), rot_z(a)),
                             o.tracker(1, Eigen::Vector3d(0.3, 0.1, -1), rot_z(-a)), 1.0 + 0.01 * k, false));
  }
  std::thread owner([&] {
    for (const auto& f : frames) src.on_message(1, true, f);
  });
  std::thread others([&] {
    for (int k = 0; k < kFrames; ++k) {
      src.on_message(2, false, frames[static_cast<std::size_t>(k)]);  // a read-only viewer
      src.on_message(3, true, frames[static_cast<std::size_t>(k)]);   // a second headset
    }
  });
  owner.join();
  others.join();
  done = true;
  loop.join();
  EXPECT_TRUE(in_order);
  EXPECT_EQ(src.read_only_messages(), kFrames);
  EXPECT_EQ(src.frames(), 1 + kFrames) << "the owner's only";
  EXPECT_EQ(src.other_sessions(), kFrames) << "the second headset ignored while the owner sends";
  EXPECT_EQ(got[0] + got[1] + heads + src.dropped(), 3 * (kFrames + 1))
      << "both arms and the head: each delivered or counted as dropped (the calibrating frame too)";
  EXPECT_EQ(src.head_frames(), kFrames + 1);
  EXPECT_EQ(src.rejected(), 0);
}

// A frame whose "t" goes backwards (or repeats) is rejected and counted, as every source's
// sample whose time does not advance; a new owner brings its own clock. Once such frames were
// delivered, and their page time made the report's input_to_command_ms.max 8e11 ms.
TEST(XrSource, FramesWhoseTimeDoesNotAdvanceAreRejected) {
  std::mt19937 rng(21);
  const Operator o = random_operator(rng);
  teleop::XrSource src({}, {ArmParams{}, ArmParams{}},
                       hand::GloveMapper(hand::builtin_layout("webxr-hand"), hand::ulna_hand_map()));
  src.on_message(1, true, message(o, o.head(), o.hanging(0), o.hanging(1), 100.0, true));  // calibrates
  ASSERT_TRUE(src.calibrated());
  const auto frame = [&](double t) {
    return message(o, o.head(), o.tracker(0, Eigen::Vector3d(0.3, -0.1, -1), rot_z(0.3)),
                   o.tracker(1, Eigen::Vector3d(0.3, 0.1, -1), rot_z(-0.3)), t, false);
  };
  for (const double t : {101.0, 50.0, 101.0, 102.0, 1.0}) src.on_message(1, true, frame(t));
  EXPECT_EQ(src.rejected(), 3) << "50 and 1 go backwards, the second 101 repeats";
  EXPECT_EQ(src.not_advancing(), 3);
  EXPECT_NE(src.last_error().find("does not advance"), std::string::npos) << src.last_error();
  src.on_message(2, true, frame(5.0));  // another session while the owner sends: ignored, not rejected
  EXPECT_EQ(src.other_sessions(), 1);
  std::vector<double> t_pages;
  src.due(
      1.0,
      [&](int side, const TrackerSample&, std::chrono::steady_clock::time_point, double t_page) {
        if (side == 0) t_pages.push_back(t_page);
      },
      [](int, const GloveSample&) {}, [](const HeadSample&) {});
  EXPECT_EQ(t_pages, (std::vector<double>{100.0, 101.0, 102.0})) << "the calibrating frame, then only frames that advance";
  EXPECT_EQ(src.frames(), 3);
}

TEST(XrSource, ALatencyIsFiniteAndNonNegative) {
  EXPECT_TRUE(teleop::is_xr_latency_ms(0.0));
  EXPECT_TRUE(teleop::is_xr_latency_ms(35.0));
  EXPECT_FALSE(teleop::is_xr_latency_ms(-0.001)) << "a page clock ahead of this machine's";
  EXPECT_FALSE(teleop::is_xr_latency_ms(8e11)) << "a page time of 0 against the epoch";
  EXPECT_FALSE(teleop::is_xr_latency_ms(std::nan("")));
  EXPECT_FALSE(teleop::is_xr_latency_ms(INFINITY));
}

// --- tracked hands: a glove, and with no controller on a forearm its arm ---

/// Human-range joint angles of a hand (webxr-hand raw values, the thumb's CMC about its rest).
std::array<double, hand::kHumanJoints> random_hand(std::mt19937& rng, double wrist = 0.0) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::array<double, hand::kHumanJoints> a{};
  a[0] = wrist * (2 * u(rng) - 1);
  a[1] = 0.5 * wrist * (2 * u(rng) - 1);
  a[2] = 0.2 + 0.8 * u(rng);   // thumb cmc abduction (in the palm's plane)
  a[3] = -0.1 + 0.9 * u(rng);  // cmc flexion (out of it)
  a[4] = 0.9 * u(rng);
  a[5] = 1.2 * u(rng);
  for (int f = 1; f < 5; ++f) {
    a[2 + 4 * f] = 0.5 * u(rng) - 0.25;  // mcp abduction
    a[3 + 4 * f] = -0.3 + 1.9 * u(rng);  // mcp flexion (a little hyperextension)
    a[4 + 4 * f] = 1.8 * u(rng);         // pip
    a[5 + 4 * f] = 1.3 * u(rng);         // dip
  }
  return a;
}

/// A flat hand: every angle 0 but the thumb's CMC at its rest.
std::array<double, hand::kHumanJoints> flat_hand() {
  std::array<double, hand::kHumanJoints> a{};
  a[2] = hand::kWebXrThumbRest[0];
  a[3] = hand::kWebXrThumbRest[1];
  return a;
}

/// A hand (its joints in W) as the page sends it: 175 numbers in the XR reference space.
nlohmann::json hand_json(const hand::XrHandPoses& j) {
  nlohmann::json out = nlohmann::json::array();
  for (const Pose& x : j) {
    const Eigen::Vector3d p = kA.transpose() * x.p;
    const Eigen::Quaterniond q(Eigen::Matrix3d(kA.transpose() * x.R));
    for (const double v : {p.x(), p.y(), p.z(), q.x(), q.y(), q.z(), q.w()}) out.push_back(v);
  }
  return out;
}

TEST(WebXrHand, AnglesRoundTripThroughTheSyntheticHand) {
  std::mt19937 rng(31);
  for (int trial = 0; trial < 500; ++trial) {
    const bool left = trial % 2;
    const auto a = random_hand(rng, 0.9);
    const Pose X_F{random_rotation(rng), Eigen::Vector3d::Random()};
    const hand::XrHandPoses j = hand::synth_webxr_hand(a, left, X_F);
    std::array<double, hand::kHumanJoints> got{};
    hand::webxr_hand_angles(j, left, &X_F.R, got);
    for (int h = 0; h < hand::kHumanJoints; ++h) {
      EXPECT_NEAR(got[h], a[h], 1e-9) << hand::human_joint_names()[h] << (left ? " left" : " right") << " trial " << trial;
    }
    hand::webxr_hand_angles(j, left, nullptr, got);
    EXPECT_EQ(got[0], 0.0) << "no forearm: the wrist's angles are 0";
    EXPECT_EQ(got[1], 0.0);
  }
}

// The WebXR Hand Input module's joint frames, checked on the synthetic hand geometrically (not
// through the angles): −Z along the bone, −Y out of the palm; a right hand's thumb on its wrist's
// −X side, a left's on +X (as in IWER's recorded Quest hand poses); flexion curls toward the palm,
// abduction turns a finger toward the thumb, wrist flexion bends the hand toward the palm
TEST(WebXrHand, TheHandInputModulesConventions) {
  for (const bool left : {false, true}) {
    const Pose X_F{Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero()};
    const auto flat = flat_hand();
    const auto j0 = hand::synth_webxr_hand(flat, left, X_F);
    const Eigen::Matrix3d W = j0[0].R;
    const auto in_wrist = [&](const hand::XrHandPoses& j, int k) { return Eigen::Vector3d(W.transpose() * (j[k].p - j[0].p)); };
    EXPECT_LT(in_wrist(j0, 9).z(), -0.1) << "the index tip ahead along the wrist's −Z";
    EXPECT_GT((left ? 1 : -1) * in_wrist(j0, 4).x(), 0.03) << "the thumb on the " << (left ? "+X" : "−X") << " side";
    EXPECT_LT((left ? 1 : -1) * in_wrist(j0, 24).x(), -0.01) << "the little finger on the other";
    EXPECT_LT((W * Eigen::Vector3d::UnitZ() - X_F.R.col(2)).norm(), 1e-12) << "a straight wrist: +Z up the forearm";
    EXPECT_LT((W * Eigen::Vector3d::UnitY() - X_F.R.col(0)).norm(), 1e-12) << "... +Y the back of the hand, the forearm's x";
    auto bent = flat;
    bent[4 + 4 * 1] = 1.2;  // index pip
    EXPECT_LT(in_wrist(hand::synth_webxr_hand(bent, left, X_F), 9).y(), in_wrist(j0, 9).y() - 0.02)
        << "flexion: toward the palm (−Y)";
    auto spread = flat;
    spread[2 + 4 * 1] = 0.3;  // index abduction
    const double toward_thumb = (in_wrist(j0, 4) - in_wrist(j0, 24)).normalized().x();
    EXPECT_GT((in_wrist(hand::synth_webxr_hand(spread, left, X_F), 9) - in_wrist(j0, 9)).x() * toward_thumb, 0.01)
        << "abduction: toward the thumb";
    auto wrist = flat;
    wrist[0] = 0.6;
    const auto jw = hand::synth_webxr_hand(wrist, left, X_F);
    EXPECT_LT((X_F.R.transpose() * (jw[9].p - jw[0].p)).x(), (X_F.R.transpose() * (j0[9].p - j0[0].p)).x() - 0.05)
        << "wrist flexion: the fingers toward the palm's side (the forearm's −x)";
  }
}

// the layout: listed, its sensors the 22 human joints; calibrated from a synthetic operator's hands
// holding the standard poses (with their own rest readings: offsets), it maps each pose to its angles
TEST(WebXrHand, ALayoutCalibratedLikeAnyGlove) {
  const auto names = hand::builtin_layout_names();
  ASSERT_NE(std::find(names.begin(), names.end(), "webxr-hand"), names.end());
  const hand::GloveLayout g = hand::builtin_layout("webxr-hand");
  ASSERT_EQ(g.sensors, hand::human_joint_names());
  std::mt19937 rng(77);
  std::normal_distribution<double> bias(0.0, 0.08), noise(0.0, 0.01);
  std::array<double, hand::kHumanJoints> rest{};  // this operator's raw reading at each joint's zero
  for (double& r : rest) r = bias(rng);
  rest[2] += hand::kWebXrThumbRest[0];
  rest[3] += hand::kWebXrThumbRest[1];
  std::vector<hand::CalibrationSample> seq;
  for (const auto& [pose, angles] : g.poses) {
    for (int k = 0; k < 10; ++k) {
      std::array<double, hand::kHumanJoints> a{};
      for (int h = 0; h < hand::kHumanJoints; ++h) a[h] = (std::isnan(angles[h]) ? 0.0 : angles[h]) + rest[h] + noise(rng);
      const Pose X_F{random_rotation(rng), Eigen::Vector3d::Zero()};
      std::array<double, hand::kHumanJoints> raw{};
      hand::webxr_hand_angles(hand::synth_webxr_hand(a, false, X_F), false, &X_F.R, raw);
      seq.push_back({pose, std::vector<double>(raw.begin(), raw.end())});
    }
  }
  const hand::CalibrationResult r = hand::calibrate(g, seq);
  ASSERT_TRUE(r.ok) << (r.problems.empty() ? "" : r.problems.front());
  hand::GloveLayout cal = g;
  cal.gain = r.gain;
  cal.offset = r.offset;
  const hand::GloveMapper mapper(cal, hand::ulna_hand_map());
  for (const auto& [pose, angles] : g.poses) {
    std::array<double, hand::kHumanJoints> raw{};
    for (int h = 0; h < hand::kHumanJoints; ++h) raw[h] = (std::isnan(angles[h]) ? 0.0 : angles[h]) + rest[h];
    std::array<double, hand::kHumanJoints> human{};
    mapper.human_angles(raw, human);
    for (int h = 0; h < hand::kHumanJoints; ++h) {
      if (std::isnan(angles[h])) continue;
      EXPECT_NEAR(human[h], angles[h], 0.02) << pose << " " << hand::human_joint_names()[h] << ": 2 sigma of the 0.01 rad noise";
    }
  }
}

/// An operator's arm with a tracked hand: the upper arm along u_C, the forearm frame R_CF (in C),
/// the hand `angles` at the wrist (webxr-hand raw values, the wrist's among them), the wrist joint
/// on the forearm's axis hand_forearm from the elbow.
hand::XrHandPoses operator_hand(const Operator& o, int s, const Eigen::Vector3d& u_C, const Eigen::Matrix3d& R_CF,
                                const std::array<double, hand::kHumanJoints>& angles, double hand_forearm) {
  const Pose c = o.C();
  const Eigen::Vector3d elbow_W = c.p + c.R * (o.p_CS[s] + o.upper * u_C.normalized());
  const Eigen::Matrix3d R_WF = c.R * R_CF;
  return hand::synth_webxr_hand(angles, s == 1, Pose{R_WF, elbow_W - hand_forearm * R_WF.col(2)});
}

std::string hands_message(const Operator& o, const std::array<std::optional<hand::XrHandPoses>, 2>& hands,
                          const std::array<std::optional<Pose>, 2>& grips, double t, bool calibrate) {
  nlohmann::json j{{"xr", 1}, {"t", t}, {"head", xr_json(o.head())}};
  for (int s = 0; s < 2; ++s) {
    const char* side = s == 0 ? "right" : "left";
    if (grips[s]) j[side] = xr_json(*grips[s]);
    if (hands[s]) j["hands"][side] = hand_json(*hands[s]);
  }
  if (calibrate) j["calibrate"] = true;
  return j.dump();
}

// hands alone: calibrated from the hanging pose (the wrist joints' frames); with a straight wrist
// the arm's samples are exactly those of a tracker mounted as the wrist joint's frame; with the
// wrist bent the forearm is estimated. How well: the estimated elbow's error against the true one
// over random postures and wrist angles, for both estimates (docs/xr.md quotes these)
TEST(XrInput, HandsAloneDriveTheArmsAndHowWell) {
  std::mt19937 rng(4242);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const std::array<ArmParams, 2> robot{ArmParams{}, ArmParams{}};
  XrOperatorOptions opt;
  Operator o = random_operator(rng);
  o.upper = opt.upper_arm;
  const auto flat = flat_hand();
  const Eigen::Vector3d down = -Eigen::Vector3d::UnitZ();
  std::array<std::optional<hand::XrHandPoses>, 2> hanging;
  for (int s = 0; s < 2; ++s) hanging[s] = operator_hand(o, s, down, Eigen::Matrix3d::Identity(), flat, opt.hand_forearm);
  const auto cal = parse_xr_frame(hands_message(o, hanging, {}, 1.0, true), nullptr);
  ASSERT_TRUE(cal);
  // the truth: a tracker mounted as the wrist joint's frame, on the forearm's axis
  op::OperatorModel truth;
  truth.torso_reference = true;
  for (int s = 0; s < 2; ++s) {
    truth.arms[s].p_CS = o.p_CS[s];
    truth.arms[s].axis_T = Eigen::Vector3d::UnitZ();
    truth.arms[s].x_T = Eigen::Vector3d::UnitY();
    truth.arms[s].p_TE = opt.hand_forearm * Eigen::Vector3d::UnitZ();
    truth.arms[s].upper_arm = o.upper;
  }
  std::vector<double> medians;
  for (const HandForearm estimate : {HandForearm::kShoulderConstrained, HandForearm::kStraightWrist}) {
    opt.hand_estimate = estimate;
    XrOperator xr(opt, robot);
    std::string why;
    ASSERT_TRUE(xr.calibrate(*cal, &why)) << why;
    for (int s = 0; s < 2; ++s) EXPECT_LT((xr.hands_model().arms[s].p_CS - o.p_CS[s]).norm(), 1e-9) << "shoulder " << s;
    std::vector<double> err;
    double worst_straight = 0.0;
    for (int k = 0; k < 400; ++k) {
      const int s = k % 2;
      // a working posture: the upper arm forward and down; the elbow a hinge bent 0.3..2 rad, the
      // forearm forward of the upper arm's line; the forearm's roll any
      const Eigen::Vector3d u_C =
          Eigen::Vector3d(0.5 + 0.5 * u(rng), (s == 0 ? -0.3 : 0.3) + 0.3 * u(rng), -0.8 + 0.3 * u(rng)).normalized();
      Eigen::Vector3d b = Eigen::Vector3d(1.0, (s == 0 ? 0.4 : -0.4) + 0.5 * u(rng), 0.5 * u(rng));
      b = (b - b.dot(u_C) * u_C).normalized();
      const double flex = 1.15 + 0.85 * u(rng);
      const Eigen::Vector3d d = std::cos(flex) * u_C + std::sin(flex) * b;  // elbow to wrist
      Eigen::Matrix3d R_CF;
      R_CF.col(2) = -d;
      R_CF.col(0) = Eigen::AngleAxisd(M_PI * u(rng), -d) * b.cross(d).normalized();
      R_CF.col(1) = R_CF.col(2).cross(R_CF.col(0));
      const Pose c = o.C();
      const Eigen::Vector3d elbow_W = c.p + c.R * (o.p_CS[s] + o.upper * u_C);
      const bool bent = k >= 100;  // the first 100: a straight wrist
      std::array<double, hand::kHumanJoints> a = flat;
      if (bent) {
        a[0] = 0.6 * u(rng);   // flexion/extension up to 34°
        a[1] = 0.35 * u(rng);  // radial/ulnar up to 20°
      }
      const hand::XrHandPoses hand_W = operator_hand(o, s, u_C, R_CF, a, opt.hand_forearm);
      std::array<std::optional<hand::XrHandPoses>, 2> hands;
      hands[s] = hand_W;
      const auto f = parse_xr_frame(hands_message(o, hands, {}, 2.0 + k, false), nullptr);
      ASSERT_TRUE(f);
      std::array<TrackerSample, 2> out;
      std::array<bool, 2> have;
      xr.samples(*f, 3.0, out, have);
      ASSERT_TRUE(have[s]);
      ASSERT_FALSE(have[1 - s]);
      const Pose T = xr.hand_tracker(hand_W, s, o.C());
      const Eigen::Vector3d elbow_est = T.p + T.R * truth.arms[s].p_TE;
      if (!bent) {
        worst_straight = std::max(worst_straight, (elbow_est - elbow_W).norm());
        const Pose expect = op::retarget(truth, s, robot[s], Pose{hand_W[0].R, hand_W[0].p}, o.C(), {}).X_ST;
        EXPECT_LT((out[s].X_ST.p - expect.p).norm(), 1e-6) << "a straight wrist is the tracker";
      } else {
        err.push_back((elbow_est - elbow_W).norm());
      }
      // the glove: the hand's own angles exactly (the message's precision); the wrist's in the
      // estimated forearm (0 for a straight wrist: the estimate is then the true forearm)
      std::array<double, hand::kHumanJoints> got{};
      ASSERT_TRUE(xr.hand_angles(*f, s, got));
      for (int h = 2; h < hand::kHumanJoints; ++h) EXPECT_NEAR(got[h], a[h], 1e-6) << hand::human_joint_names()[h];
      if (!bent) {
        EXPECT_NEAR(got[0], 0.0, 1e-6) << "a straight wrist's pitch";
        EXPECT_NEAR(got[1], 0.0, 1e-6) << "... and yaw";
      }
    }
    EXPECT_LT(worst_straight, 1e-6) << "a straight wrist: the elbow exact";
    std::sort(err.begin(), err.end());
    const double median = err[err.size() / 2], p95 = err[err.size() * 95 / 100];
    std::printf(
        "hands alone, %s: elbow error with the wrist bent (up to 34 deg flexion, 20 deg deviation; the elbow bent "
        "0.3..2 rad): median %.1f mm, "
        "p95 %.1f mm, max %.1f mm\n",
        estimate == HandForearm::kShoulderConstrained ? "shoulder-constrained" : "straight wrist", 1e3 * median, 1e3 * p95,
        1e3 * err.back());
    // a bent wrist turns the straight-wrist forearm by the wrist's angle θ: its elbow is off by at
    // most 2 L sin(θ/2). The constrained estimate moves that elbow onto the arm's circle, within θ
    // of the straight wrist's line as the true one is: at most 2 L sin(θ) off
    const double theta = std::hypot(0.6, 0.35), L = opt.hand_forearm;
    const double bound = estimate == HandForearm::kStraightWrist ? 2.0 * L * std::sin(theta / 2.0) : 2.0 * L * std::sin(theta);
    EXPECT_LT(err.back(), bound + 1e-6);
    medians.push_back(median);
  }
  EXPECT_LT(medians[0], medians[1]) << "the default (shoulder-constrained) is the better estimate, in the median";
}

// the estimate is continuous: the wrist moved out along a line through the arm's full reach, and
// the wrist bent past the 40° cap, the estimated elbow moves by no more than the wrist does
TEST(XrInput, TheHandsAloneEstimateIsContinuousAtTheReachAndTheBendLimits) {
  std::mt19937 rng(5);
  XrOperatorOptions opt;
  Operator o = random_operator(rng);
  o.upper = opt.upper_arm;
  std::array<std::optional<hand::XrHandPoses>, 2> hanging;
  for (int s = 0; s < 2; ++s)
    hanging[s] = operator_hand(o, s, -Eigen::Vector3d::UnitZ(), Eigen::Matrix3d::Identity(), flat_hand(), opt.hand_forearm);
  const auto cal = parse_xr_frame(hands_message(o, hanging, {}, 1.0, true), nullptr);
  ASSERT_TRUE(cal);
  XrOperator xr(opt, {ArmParams{}, ArmParams{}});
  ASSERT_TRUE(xr.calibrate(*cal, nullptr));
  const Pose C = o.C();
  const Eigen::Vector3d shoulder = C.p + C.R * o.p_CS[0];
  const double reach = o.upper + opt.hand_forearm;
  auto elbow = [&](const hand::XrHandPoses& j) {
    const Pose T = xr.hand_tracker(j, 0, C);
    return Eigen::Vector3d(T.p + T.R * (opt.hand_forearm * Eigen::Vector3d::UnitZ()));
  };
  // the reach: the forearm frame fixed (pointing forward, a little bent up from the line), the
  // wrist from 0.8 to 1.2 of the reach along a forward line through the shoulder
  Eigen::Matrix3d R_WF;
  R_WF.col(2) = -Eigen::Vector3d(1.0, 0.0, 0.15).normalized();  // z toward the elbow: back
  R_WF.col(0) = Eigen::Vector3d::UnitZ().cross(R_WF.col(2)).normalized().cross(R_WF.col(2)).normalized();
  R_WF.col(1) = R_WF.col(2).cross(R_WF.col(0));
  double worst = 0.0;
  Eigen::Vector3d prev;
  for (int k = 0; k <= 400; ++k) {
    const double d = reach * (0.8 + 0.4 * k / 400.0), step = reach * 0.4 / 400.0;
    const auto j = hand::synth_webxr_hand(flat_hand(), false, Pose{R_WF, shoulder + d * (C.R * Eigen::Vector3d::UnitX())});
    const Eigen::Vector3d e = elbow(j);
    if (k > 0) worst = std::max(worst, (e - prev).norm() / step);
    prev = e;
  }
  EXPECT_LT(worst, 3.0) << "across the reach: the elbow moves at most a few times the wrist's step";
  // the bend: the wrist flexed from 0 to 80° at a fixed forearm, in 0.2° steps
  worst = 0.0;
  const Eigen::Vector3d u_C = Eigen::Vector3d(0.6, -0.3, -0.7).normalized();
  for (int k = 0; k <= 400; ++k) {
    auto a = flat_hand();
    a[0] = 1.4 * k / 400.0;
    const Eigen::Vector3d e = elbow(operator_hand(o, 0, u_C, Eigen::Matrix3d::Identity(), a, opt.hand_forearm));
    if (k > 0) worst = std::max(worst, (e - prev).norm());
    prev = e;
  }
  EXPECT_LT(worst, 2.0 * opt.hand_forearm * (1.4 / 400.0) + 1e-3) << "past the bend limit: no jump [m per step]";
}

// a side calibrated from its hand alone has no controller mounting: a controller that appears
// there is not used (the hand still is) until a calibration with it
TEST(XrInput, AControllerAfterAHandsOnlyCalibrationIsNotUsed) {
  std::mt19937 rng(6);
  XrOperatorOptions opt;
  Operator o = random_operator(rng);
  std::array<std::optional<hand::XrHandPoses>, 2> hanging;
  for (int s = 0; s < 2; ++s)
    hanging[s] = operator_hand(o, s, -Eigen::Vector3d::UnitZ(), Eigen::Matrix3d::Identity(), flat_hand(), opt.hand_forearm);
  XrOperator xr(opt, {ArmParams{}, ArmParams{}});
  ASSERT_TRUE(xr.calibrate(*parse_xr_frame(hands_message(o, hanging, {}, 1.0, true), nullptr), nullptr));
  EXPECT_FALSE(xr.controller_calibrated(0));
  std::array<std::optional<Pose>, 2> grips;
  grips[0] = o.hanging(0);
  auto f = parse_xr_frame(hands_message(o, hanging, grips, 2.0, false), nullptr);
  ASSERT_TRUE(f);
  EXPECT_EQ(xr.arm_source(*f, 0), XrArmSource::kHand) << "the hand, not the uncalibrated controller";
  std::array<std::optional<hand::XrHandPoses>, 2> none;
  f = parse_xr_frame(hands_message(o, none, grips, 3.0, false), nullptr);
  std::array<TrackerSample, 2> out;
  std::array<bool, 2> have{true, true};
  xr.samples(*f, 1.0, out, have);
  EXPECT_FALSE(have[0]) << "the controller alone: no sample";
  // calibrated with the controllers: used
  std::string why;
  const auto both = parse_xr_frame(message(o, o.head(), o.hanging(0), o.hanging(1), 4.0, true), &why);
  ASSERT_TRUE(both) << why;
  ASSERT_TRUE(xr.calibrate(*both, &why)) << why;
  EXPECT_TRUE(xr.controller_calibrated(0));
  xr.samples(*f, 1.0, out, have);
  EXPECT_TRUE(have[0]);
}

// a controller on the forearm and the hand tracked (both, where the runtime allows): the arm from
// the controller, the wrist's angles in the controller's (calibrated) forearm
TEST(XrInput, ControllerAndHandTogether) {
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Operator o = random_operator(rng);
  XrOperatorOptions opt;
  opt.upper_arm = o.upper;
  opt.forearm = o.forearm;
  XrOperator xr(opt, {ArmParams{}, ArmParams{}});
  const auto cal = parse_xr_frame(message(o, o.head(), o.hanging(0), o.hanging(1), 1.0, true), nullptr);
  ASSERT_TRUE(cal);
  ASSERT_TRUE(xr.calibrate(*cal, nullptr));
  for (int k = 0; k < 50; ++k) {
    const int s = k % 2;
    const Eigen::Vector3d u_C(u(rng), u(rng), -1.0);
    const Eigen::Matrix3d R_CF = random_rotation(rng);
    const auto a = random_hand(rng, 0.8);
    std::array<std::optional<hand::XrHandPoses>, 2> hands;
    hands[s] = operator_hand(o, s, u_C, R_CF, a, opt.hand_forearm);
    std::array<std::optional<Pose>, 2> grips;
    grips[s] = o.tracker(s, u_C, R_CF);
    const auto f = parse_xr_frame(hands_message(o, hands, grips, 2.0 + k, false), nullptr);
    ASSERT_TRUE(f);
    EXPECT_EQ(xr.arm_source(*f, s), XrArmSource::kController);
    std::array<double, hand::kHumanJoints> got{};
    ASSERT_TRUE(xr.hand_angles(*f, s, got));
    for (int h = 0; h < hand::kHumanJoints; ++h)
      EXPECT_NEAR(got[h], a[h], 1e-6) << hand::human_joint_names()[h] << " posture " << k;
  }
}

TEST(XrInput, BadHandsAreRefusedSayingWhy) {
  const std::string head = R"({"xr": 1, "t": 1, "head": {"p": [0, 1.6, 0], "q": [0, 0, 0, 1]}, )";
  nlohmann::json good = nlohmann::json::array();
  for (int k = 0; k < 25; ++k) {
    for (const double v : {0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0}) good.push_back(v);
  }
  std::string error;
  const auto ok = parse_xr_frame(head + R"("hands": {"left": )" + good.dump() + "}}", &error);
  ASSERT_TRUE(ok) << error;
  EXPECT_TRUE(ok->hand[1]);
  EXPECT_FALSE(ok->hand[0]);
  nlohmann::json short_hand = good;
  short_hand.erase(short_hand.size() - 1);
  nlohmann::json far = good, bad_q = good, text = good;
  far[7 * 3 + 1] = 1e3;
  for (int c = 3; c < 7; ++c) bad_q[7 * 9 + c] = 0.0;
  text[7 * 24] = "x";
  const std::pair<std::string, std::string> cases[] = {
      {head + R"("hands": [1]})", "\"hands\" must be an object"},
      {head + R"("hands": {"right": )" + short_hand.dump() + "}}", "175 numbers"},
      {head + R"("hands": {"right": )" + far.dump() + "}}", "thumb-phalanx-distal is more than 100 m"},
      {head + R"("hands": {"right": )" + bad_q.dump() + "}}", "index-finger-tip's orientation"},
      {head + R"("hands": {"left": )" + text.dump() + "}}", "hands.left: joint pinky-finger-tip has a non-number"},
  };
  for (const auto& [t, says] : cases) {
    EXPECT_FALSE(parse_xr_frame(t, &error)) << says;
    EXPECT_NE(error.find(says), std::string::npos) << error;
  }
}

// the source: a tracked hand's frames become glove samples on the robot's hand (here ulna's, one
// to one: the human angles), beside the arm's tracker samples
TEST(XrSource, HandsBecomeGloveSamples) {
  std::mt19937 rng(12);
  Operator o = random_operator(rng);
  teleop::XrSource src({}, {ArmParams{}, ArmParams{}},
                       hand::GloveMapper(hand::builtin_layout("webxr-hand"), hand::ulna_hand_map()));
  const auto a = random_hand(rng);
  std::array<std::optional<hand::XrHandPoses>, 2> hands;
  hands[1] = operator_hand(o, 1, Eigen::Vector3d(0.3, 0.2, -1), Eigen::Matrix3d::Identity(), a, 0.26);
  src.on_message(1, true, hands_message(o, hands, {}, 0.2, false));  // before the calibration: nothing moves
  src.due(
      0.3,
      [](int, const TrackerSample&, std::chrono::steady_clock::time_point, double) {
        ADD_FAILURE() << "an arm sample before calibration";
      },
      [](int, const GloveSample&) { ADD_FAILURE() << "a glove sample before calibration"; },
      [](const HeadSample&) { ADD_FAILURE() << "a head sample before calibration"; });
  src.on_message(1, true, message(o, o.head(), o.hanging(0), o.hanging(1), 0.5, true));
  ASSERT_TRUE(src.calibrated());
  src.on_message(1, true, hands_message(o, hands, {}, 1.0, false));
  int trackers = 0, gloves = 0, heads = 0;
  src.due(
      2.0, [&](int side, const TrackerSample&, std::chrono::steady_clock::time_point, double) { trackers += side == 1; },
      [&](int side, const GloveSample& g) {
        ++gloves;
        EXPECT_EQ(side, 1);
        EXPECT_EQ(g.t, 2.0);
        EXPECT_NEAR(g.hand[1 * 4 + 2], a[2 + 1 * 4 + 2], 1e-6) << "the index PIP";
        EXPECT_NEAR(g.hand[0], a[2] - hand::kWebXrThumbRest[0], 1e-6) << "the thumb's CMC abduction, less its rest";
      },
      [&](const HeadSample&) { ++heads; });
  EXPECT_EQ(gloves, 1);
  EXPECT_EQ(trackers, 2) << "the calibrating frame's, and the hand's arm";
  EXPECT_EQ(src.hand_frames(1), 1) << "the calibrated frame's only";
  EXPECT_EQ(src.hand_arm_samples(1), 1);
  EXPECT_EQ(heads, 2) << "the calibrating frame's head, and the next";
  EXPECT_EQ(src.head_frames(), 2);
}

// The glove calibration from a headset (ulna run --xr --record-hands): frames labelled with a
// pose give the tracked hands' raw values for that pose; a sequence of the layout's poses, held
// by an operator whose thumb rests elsewhere than the layout's default, calibrates as any glove's
// (ulna glove calibrate: offsets recovered)
TEST(XrSource, LabelledHandPosesCalibrateTheWebXrHand) {
  std::mt19937 rng(14);
  const Operator o = random_operator(rng);
  const hand::GloveLayout layout = hand::builtin_layout("webxr-hand");
  teleop::XrSource src({}, {ArmParams{}, ArmParams{}}, hand::GloveMapper(layout, hand::ulna_hand_map()));
  src.record_hand_poses(true);
  src.on_message(1, true, message(o, o.head(), o.hanging(0), o.hanging(1), 0.5, true));
  ASSERT_TRUE(src.calibrated());
  std::array<double, hand::kHumanJoints> truth_offset{};  // this operator's: the thumb's rest 0.1 rad off the default
  std::uniform_real_distribution<double> off(-0.1, 0.1);
  for (std::size_t i = 0; i < truth_offset.size(); ++i) truth_offset[i] = layout.offset[i] + off(rng);
  std::normal_distribution<double> noise(0.0, 0.005);
  std::vector<hand::CalibrationSample> samples;
  double t = 1.0;
  auto collect = [&] {
    src.due(
        t, [](int, const TrackerSample&, std::chrono::steady_clock::time_point, double) {}, [](int, const GloveSample&) {},
        [](const HeadSample&) {},
        [&](int, std::string_view pose, const std::array<double, hand::kHumanJoints>& raw) {
          samples.push_back({std::string(pose), std::vector<double>(raw.begin(), raw.end())});
        });
  };
  for (const auto& [name, angles] : layout.poses) {
    for (int k = 0; k < 20; ++k) {
      std::array<double, hand::kHumanJoints> raw{};  // what the hand's geometry measures: angle / gain + offset
      for (std::size_t i = 0; i < raw.size(); ++i) {
        const double a = std::isnan(angles[i]) ? 0.2 : angles[i];
        raw[i] = a / layout.gain[i] + truth_offset[i] + noise(rng);
      }
      std::array<std::optional<hand::XrHandPoses>, 2> hands;
      for (int s = 0; s < 2; ++s)
        hands[s] = operator_hand(o, s, -Eigen::Vector3d::UnitZ(), Eigen::Matrix3d::Identity(), raw, 0.26);
      // the controllers on the forearms: the wrist measured in the forearm exactly (hands alone, in
      // the forearm's estimate: the wrist's offsets came back 0.015 rad off)
      nlohmann::json j = nlohmann::json::parse(hands_message(o, hands, {o.hanging(0), o.hanging(1)}, t, false));
      j["hand_pose"] = name;
      src.on_message(1, true, j.dump());
      t += 0.011;
    }
    collect();
  }
  EXPECT_EQ(samples.size(), 2 * 20 * layout.poses.size()) << "both hands in every labelled frame";
  EXPECT_EQ(src.hand_pose_samples(), static_cast<long>(samples.size()));
  const hand::CalibrationResult r = hand::calibrate(layout, samples);
  EXPECT_TRUE(r.ok) << (r.problems.empty() ? "" : r.problems.front());
  double worst = 0.0;
  std::size_t worst_i = 0;
  for (std::size_t i = 0; i < truth_offset.size(); ++i) {
    if (std::abs(r.offset[i] - truth_offset[i]) > worst) worst = std::abs(r.offset[i] - truth_offset[i]), worst_i = i;
  }
  std::printf("  %zu labelled hands: offsets within %.4f rad of the operator's (worst: %s)\n", samples.size(), worst,
              layout.sensors[worst_i].c_str());
  EXPECT_LT(worst, 0.01) << "two standard deviations of a mean of 40 samples of 5 mrad noise, with margin";
  // a pose the layout does not have: counted, nothing recorded (the hands tracked in that frame)
  std::array<std::optional<hand::XrHandPoses>, 2> hands;
  for (int s = 0; s < 2; ++s)
    hands[s] = operator_hand(o, s, -Eigen::Vector3d::UnitZ(), Eigen::Matrix3d::Identity(),
                             std::array<double, hand::kHumanJoints>{}, 0.26);
  nlohmann::json j = nlohmann::json::parse(hands_message(o, hands, {o.hanging(0), o.hanging(1)}, t, false));
  j["hand_pose"] = "jazz_hands";
  src.on_message(1, true, j.dump());
  EXPECT_EQ(src.hand_pose_unknown(), 1);
  const std::size_t before = samples.size();
  collect();
  EXPECT_EQ(samples.size(), before);
}

// --- the calibration that checks itself, one operator at a time, the clutch and the stop
// (docs/xr.md) ---

/// A message with extra fields (the buttons, the page's name, a command).
std::string message_with(const std::string& base, const nlohmann::json& extra) {
  nlohmann::json j = nlohmann::json::parse(base);
  for (auto it = extra.begin(); it != extra.end(); ++it) j[it.key()] = it.value();
  return j.dump();
}

/// An elbow-at-the-side posture: the upper arm hanging, the forearm forward (F's z, toward the
/// elbow, points backward).
const Eigen::Matrix3d kForearmForward = Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();

teleop::XrSource make_source() {
  return teleop::XrSource({}, {ArmParams{}, ArmParams{}},
                          hand::GloveMapper(hand::builtin_layout("webxr-hand"), hand::ulna_hand_map()));
}

/// Every tracker sample a due() gives, per side.
std::array<std::vector<TrackerSample>, 2> take(teleop::XrSource& src, double t) {
  std::array<std::vector<TrackerSample>, 2> out;
  src.due(
      t,
      [&](int side, const TrackerSample& s, std::chrono::steady_clock::time_point, double) {
        out[static_cast<std::size_t>(side)].push_back(s);
      },
      [](int, const GloveSample&) {}, [](const HeadSample&) {});
  return out;
}

// Once a calibration was accepted in any pose: with the forearms held forward it was taken as
// "arms hanging", and every reach afterwards went inward and down. The pose is checked first.
TEST(XrInput, ACalibrationIsCheckedBeforeItIsTaken) {
  std::mt19937 rng(31);
  const std::array<ArmParams, 2> robot{ArmParams{}, ArmParams{}};
  for (int trial = 0; trial < 10; ++trial) {
    const Operator o = random_operator(rng);
    XrOperator xr({}, robot);
    std::string why;
    const Pose fwd0 = o.tracker(0, -Eigen::Vector3d::UnitZ(), kForearmForward),
               fwd1 = o.tracker(1, -Eigen::Vector3d::UnitZ(), kForearmForward);
    auto f = parse_xr_frame(message(o, o.head(), fwd0, fwd1, 1.0, true), nullptr);
    ASSERT_TRUE(f);
    EXPECT_FALSE(xr.calibrate(*f, &why)) << "forearms forward taken as hanging, trial " << trial;
    EXPECT_NE(why.find("below the shoulders"), std::string::npos) << why;
    EXPECT_NE(why.find("let both arms hang"), std::string::npos) << why;
    EXPECT_FALSE(xr.calibrated());
    // one arm hanging, the other raised a little forward (30°): the forearm is not vertical
    const Eigen::Vector3d tilted(std::sin(0.5), 0.0, -std::cos(0.5));
    const Eigen::Matrix3d R_tilt =
        Eigen::AngleAxisd(-0.5, Eigen::Vector3d::UnitY()).toRotationMatrix();  // F's z up the forearm line
    f = parse_xr_frame(message(o, o.head(), o.hanging(0), o.tracker(1, tilted, R_tilt), 1.0, true), nullptr);
    EXPECT_FALSE(xr.calibrate(*f, &why));
    EXPECT_NE(why.find("left arm is "), std::string::npos) << why;
    EXPECT_NE(why.find("° from vertical (at most 20°)"), std::string::npos) << why;
    // the controllers swapped (each on the other forearm)
    f = parse_xr_frame(message(o, o.head(), o.hanging(1), o.hanging(0), 1.0, true), nullptr);
    EXPECT_FALSE(xr.calibrate(*f, &why));
    EXPECT_NE(why.find("swapped"), std::string::npos) << why;
    // the head on the floor: not a person's
    Operator low = o;
    low.p_WC.z() = 0.3;
    f = parse_xr_frame(message(low, low.head(), low.hanging(0), low.hanging(1), 1.0, true), nullptr);
    EXPECT_FALSE(xr.calibrate(*f, &why));
    EXPECT_NE(why.find("above the floor"), std::string::npos) << why;
    EXPECT_FALSE(xr.calibrated());
    // hanging: accepted, and a reach then lands where the posture model's own retargeting puts it
    f = parse_xr_frame(message(o, o.head(), o.hanging(0), o.hanging(1), 2.0, true), nullptr);
    ASSERT_TRUE(xr.calibrate(*f, &why)) << why;
    for (int s = 0; s < 2; ++s) {
      const auto& pts = xr.calibration_points().shoulder_elbow_tracker[static_cast<std::size_t>(s)];
      const Eigen::Vector3d grip = kA.transpose() * o.hanging(s).p;
      EXPECT_LT((pts[2] - grip).norm(), 1e-9) << "what was taken: the grip";
      EXPECT_NEAR(pts[0].y() - pts[2].y(), o.upper + o.forearm, 1e-9) << "the shoulder above it";
    }
    const Eigen::Vector3d reach0(0.7, -0.1, -0.5), reach1(0.7, 0.1, -0.5);
    const Pose t0 = o.tracker(0, reach0, kForearmForward), t1 = o.tracker(1, reach1, kForearmForward);
    f = parse_xr_frame(message(o, o.head(), t0, t1, 3.0, false), nullptr);
    std::array<TrackerSample, 2> out;
    std::array<bool, 2> have;
    xr.samples(*f, 3.0, out, have);
    ASSERT_TRUE(have[0] && have[1]);
    for (int s = 0; s < 2; ++s) {
      const Pose expect = op::retarget(o.truth(), s, robot[s], s == 0 ? t0 : t1, o.C(), {}).X_ST;
      EXPECT_LT((out[s].X_ST.p - expect.p).norm(), 0.01) << "the wrist within 1 cm, arm " << s << ", trial " << trial;
    }
  }
}

TEST(XrSource, ARefusedCalibrationSaysWhyInTheStateAndIsCounted) {
  std::mt19937 rng(32);
  const Operator o = random_operator(rng);
  auto src = make_source();
  const Pose fwd0 = o.tracker(0, -Eigen::Vector3d::UnitZ(), kForearmForward),
             fwd1 = o.tracker(1, -Eigen::Vector3d::UnitZ(), kForearmForward);
  src.on_message(1, true, message(o, o.head(), fwd0, fwd1, 1.0, true));
  EXPECT_FALSE(src.calibrated());
  EXPECT_EQ(src.calibration_refusals(), 1);
  nlohmann::json st = src.status();
  EXPECT_FALSE(st["calibration"]["calibrated"].get<bool>());
  ASSERT_TRUE(st["calibration"]["refused"].is_string());
  EXPECT_NE(st["calibration"]["refused"].get<std::string>().find("below the shoulders"), std::string::npos) << st.dump();
  EXPECT_TRUE(take(src, 1.0)[0].empty()) << "nothing moves";
  src.on_message(1, true, message(o, o.head(), o.hanging(0), o.hanging(1), 1.1, false));  // the button released
  src.on_message(1, true, message(o, o.head(), o.hanging(0), o.hanging(1), 1.2, true));
  ASSERT_TRUE(src.calibrated());
  st = src.status();
  EXPECT_TRUE(st["calibration"]["refused"].is_null());
  const auto& grip = st["calibration"]["arms_xr"]["right"]["tracker"];
  const Eigen::Vector3d sent = kA.transpose() * o.hanging(0).p;
  EXPECT_NEAR(grip[0].get<double>(), sent.x(), 1e-9) << "the state shows what was taken";
  EXPECT_NEAR(grip[1].get<double>(), sent.y(), 1e-9);
  EXPECT_TRUE(st["calibration"]["arms_xr"]["left"]["shoulder"].is_array());
}

// Re-calibration is explicit: a press while calibrated asks to confirm; a second press within
// kConfirmWindow (the page's clock) re-calibrates; a lone press changes nothing.
TEST(XrSource, ReCalibrationNeedsASecondPress) {
  std::mt19937 rng(33);
  const Operator o = random_operator(rng);
  auto src = make_source();
  auto frame = [&](const Operator& op, double t, bool press) {
    return message(op, op.head(), op.hanging(0), op.hanging(1), t, press);
  };
  src.on_message(1, true, frame(o, 1.0, true));
  ASSERT_EQ(src.calibrations(), 1);
  const Eigen::Vector3d shoulder = src.model().arms[0].p_CS;
  Operator moved = o;
  moved.p_CS[0].z() += 0.03;  // a new operator pose: its shoulder elsewhere
  src.on_message(1, true, frame(moved, 2.0, false));
  src.on_message(1, true, frame(moved, 3.0, true));  // one press: asks to confirm
  EXPECT_EQ(src.calibrations(), 1);
  EXPECT_TRUE(src.status()["calibration"]["confirm"].get<bool>());
  EXPECT_LT((src.model().arms[0].p_CS - shoulder).norm(), 1e-12) << "a lone press changes nothing";
  src.on_message(1, true, frame(moved, 7.0, false));
  src.on_message(1, true, frame(moved, 7.1, true));  // 4.1 s later: asks again
  EXPECT_EQ(src.calibrations(), 1);
  src.on_message(1, true, frame(moved, 7.5, false));
  src.on_message(1, true, frame(moved, 8.0, true));  // the second press within 3 s
  EXPECT_EQ(src.calibrations(), 2);
  EXPECT_LT((src.model().arms[0].p_CS - moved.p_CS[0]).norm(), 1e-9);
  EXPECT_FALSE(src.status()["calibration"]["confirm"].get<bool>());
}

// One operator at a time, visibly: once a second page with the token took over silently after
// the first was quiet for 1 s. Now it is refused, and the state names who holds control (since
// when) and who was refused, until the holder releases it, closes, or is silent for the
// take-over time.
TEST(XrSource, OneOperatorAtATime) {
  std::mt19937 rng(34);
  const Operator o = random_operator(rng);
  auto src = make_source();
  auto frame = [&](double t, const char* page) {
    return message_with(message(o, o.head(), o.hanging(0), o.hanging(1), t, false), {{"page", page}});
  };
  src.on_message(1, true, message_with(message(o, o.head(), o.hanging(0), o.hanging(1), 1.0, true), {{"page", "one"}}));
  ASSERT_TRUE(src.calibrated());
  std::this_thread::sleep_for(std::chrono::milliseconds(1200));  // the first page quiet for longer than the old 1 s
  src.on_message(2, true, frame(50.0, "two"));
  EXPECT_EQ(src.other_sessions(), 1) << "refused";
  EXPECT_EQ(src.takeovers(), 0);
  nlohmann::json c = src.status()["control"];
  EXPECT_EQ(c["holder"]["page"], "one");
  EXPECT_GT(c["holder"]["held_s"].get<double>(), 1.0);
  EXPECT_EQ(c["refused"]["page"], "two");
  EXPECT_EQ(c["takeover_after_s"], teleop::XrSource::kTakeoverAfter);
  EXPECT_EQ(take(src, 1.0)[0].size(), 1u) << "the holder's calibrating frame only";
  // the holder releases control: the other page takes it, its arms held until it engages
  src.on_message(2, true, message_with(frame(51.0, "two"), {{"cmd", "release"}}));  // not its own to release
  EXPECT_EQ(src.releases(), 0);
  src.on_message(1, true, message_with(frame(2.0, "one"), {{"cmd", "release"}}));
  EXPECT_EQ(src.releases(), 1);
  EXPECT_TRUE(src.status()["control"]["holder"].is_null());
  src.on_message(2, true, frame(52.0, "two"));
  EXPECT_EQ(src.status()["control"]["holder"]["page"], "two");
  EXPECT_FALSE(src.engaged()) << "a page taking control does not move the arms until it engages";
  // the holder's session closes: control is free
  src.on_closed(2);
  EXPECT_TRUE(src.status()["control"]["holder"].is_null());
  EXPECT_EQ(src.releases(), 2);
  // a holder silent for the take-over time (here 0.2 s) is gone
  auto quick = make_source();
  quick.set_takeover_after(0.2);
  quick.on_message(1, true, frame(1.0, "one"));
  quick.on_message(2, true, frame(5.0, "two"));
  EXPECT_EQ(quick.other_sessions(), 1);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  quick.on_message(2, true, frame(6.0, "two"));
  EXPECT_EQ(quick.takeovers(), 1);
  EXPECT_EQ(quick.status()["control"]["holder"]["page"], "two");
}

// The clutch: B/Y disengages (the arms hold: the last samples again, however the hand moves)
// and engages again re-anchored, so the arm does not jump to where the hand went meanwhile.
TEST(XrSource, TheClutchHoldsAndReEngagesWithoutAJump) {
  std::mt19937 rng(35);
  const Operator o = random_operator(rng);
  auto src = make_source();
  auto at = [&](const Eigen::Vector3d& reach_right, double t, bool clutch) {
    const Pose t0 = o.tracker(0, reach_right, kForearmForward),
               t1 = o.tracker(1, Eigen::Vector3d(0.5, 0.1, -0.8), kForearmForward);
    return message_with(message(o, o.head(), t0, t1, t, false), {{"clutch", clutch}});
  };
  src.on_message(1, true, message(o, o.head(), o.hanging(0), o.hanging(1), 1.0, true));
  ASSERT_TRUE(src.engaged()) << "a calibration engages";
  const Eigen::Vector3d a(0.5, -0.1, -0.8), b(0.9, -0.3, -0.1);  // upper-arm directions, far apart
  src.on_message(1, true, at(a, 2.0, false));
  const TrackerSample held = take(src, 2.0)[0].back();
  src.on_message(1, true, at(a, 2.1, true));  // press: disengaged
  EXPECT_FALSE(src.engaged());
  for (int k = 0; k < 10; ++k) src.on_message(1, true, at(a + 0.1 * k * (b - a), 2.2 + 0.01 * k, false));
  const auto during = take(src, 3.0)[0];
  ASSERT_EQ(during.size(), 11u) << "the held sample every frame: the arm holds (not a stale input)";
  for (const auto& s : during) EXPECT_LT((s.X_ST.p - held.X_ST.p).norm(), 1e-12);
  src.on_message(1, true, at(b, 3.0, true));  // press at b: engaged, re-anchored
  EXPECT_TRUE(src.engaged());
  const TrackerSample first = take(src, 3.1)[0].back();
  EXPECT_LT((first.X_ST.p - held.X_ST.p).norm(), 1e-9) << "no jump on engaging";
  EXPECT_LT((first.X_ST.R - held.X_ST.R).norm(), 1e-9);
  const Eigen::Vector3d b2 = b + Eigen::Vector3d(-0.1, 0.0, -0.1);
  src.on_message(1, true, at(b2, 3.2, false));
  const TrackerSample next = take(src, 3.2)[0].back();
  EXPECT_GT((next.X_ST.p - first.X_ST.p).norm(), 0.01) << "and it follows the hand from there";
  EXPECT_EQ(src.clutch_presses(), 2);
}

// The stop (a thumbstick pressed): no tracker samples (the arms hold, then stop safely, as
// /control?cmd=stop's stopped input does) until engaged again with B/Y; held 2 s, the end of
// the session.
TEST(XrSource, TheStopStopsTheArmsAndHeldEndsTheSession) {
  std::mt19937 rng(36);
  const Operator o = random_operator(rng);
  auto src = make_source();
  auto frame = [&](double t, bool stop, bool clutch = false) {
    return message_with(message(o, o.head(), o.hanging(0), o.hanging(1), t, false), {{"stop", stop}, {"clutch", clutch}});
  };
  src.on_message(1, true, message(o, o.head(), o.hanging(0), o.hanging(1), 1.0, true));
  const TrackerSample held = take(src, 1.0)[0].back();
  src.on_message(1, true, frame(1.1, true));
  src.on_message(1, true, frame(1.2, false));
  src.on_message(1, true, frame(1.3, false));
  EXPECT_EQ(src.stops(), 1);
  EXPECT_TRUE(take(src, 1.3)[0].empty()) << "stopped: no tracker samples";
  EXPECT_FALSE(src.end_requested());
  EXPECT_TRUE(src.status()["clutch"]["stopped"].get<bool>());
  src.on_message(1, true, frame(1.4, false, true));  // B/Y: engaged again, no jump
  const auto again = take(src, 1.4)[0];
  ASSERT_EQ(again.size(), 1u);
  EXPECT_LT((again[0].X_ST.p - held.X_ST.p).norm(), 1e-9);
  for (int k = 0; k <= 20; ++k) src.on_message(1, true, frame(2.0 + 0.1 * k, true));  // held 2 s
  EXPECT_TRUE(src.end_requested());
  EXPECT_EQ(src.stops(), 2);
  auto page = make_source();
  page.on_message(1, true, nlohmann::json{{"xr", 1}, {"t", 1.0}, {"cmd", "end_session"}}.dump());  // the page's "end session"
  EXPECT_TRUE(page.end_requested());
}

TEST(XrInput, TheButtonsAndCommandsAreCheckedSayingWhy) {
  std::string why;
  const std::string head = R"("head": {"p": [0, 1.6, 0], "q": [0, 0, 0, 1]})";
  EXPECT_FALSE(parse_xr_frame(R"({"xr": 1, "t": 1, )" + head + R"(, "clutch": 1})", &why));
  EXPECT_NE(why.find("\"clutch\" must be true or false"), std::string::npos) << why;
  EXPECT_FALSE(parse_xr_frame(R"({"xr": 1, "t": 1, )" + head + R"(, "stop": "yes"})", &why));
  EXPECT_NE(why.find("\"stop\""), std::string::npos) << why;
  EXPECT_FALSE(parse_xr_frame(R"({"xr": 1, "t": 1, "cmd": "shutdown"})", &why));
  EXPECT_NE(why.find("\"cmd\" must be"), std::string::npos) << why;
  EXPECT_FALSE(parse_xr_frame(R"({"xr": 1, "t": 1, )" + head + R"(, "page": "Not A Word"})", &why));
  EXPECT_NE(why.find("\"page\""), std::string::npos) << why;
  const auto f = parse_xr_frame(R"({"xr": 1, "t": 1, "cmd": "release", "page": "k3x"})", &why);
  ASSERT_TRUE(f) << why;
  EXPECT_EQ(f->cmd, XrCommand::kRelease);
  EXPECT_EQ(f->page, "k3x");
}

}  // namespace
}  // namespace ulna::io

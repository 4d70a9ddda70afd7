// Episodes: the queue between the cycle and the writer, the cycle's hand-off (allocation-free),
// Controller::follow (the replay's torque laws are the cycle's, bit for bit), and the reader
// on files that are not episodes, are damaged or are cut short. The file's layout is checked by
// an independent reader (h5py) in test_episode.py.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <functional>
#include <fstream>
#include <random>
#include <thread>

#include "episode/episode_file.hpp"
#include "episode/h5.hpp"
#include "episode/layout.hpp"
#include "episode/video.hpp"
#include "sim/robot_context.hpp"
#include "sim/sim_robot.hpp"
#include "support/allocation_counter.hpp"
#include "taps/episode_recorder.hpp"
#include "replay/episode_replay.hpp"
#include "teleop/report_html.hpp"
#include "teleop/teleop.hpp"
#include "teleop/row_ring.hpp"
#include "ulna/robot_poses.hpp"
#include "ulna/scenarios.hpp"

namespace ulna {
namespace {

namespace fs = std::filesystem;

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("ulna-test-episode-" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d / name;
}

TEST(RowRing, IsABoundedFifo) {
  teleop::RowRing ring(4, 3);
  EXPECT_EQ(ring.peek(), nullptr);
  for (int k = 0; k < 4; ++k) {
    double* r = ring.claim();
    ASSERT_NE(r, nullptr) << k;
    r[0] = k, r[1] = 10 * k, r[2] = 100 * k;
    ring.publish();
  }
  EXPECT_EQ(ring.claim(), nullptr) << "full: the producer is told, not blocked";
  EXPECT_EQ(ring.size(), 4u);
  for (int k = 0; k < 4; ++k) {
    const double* r = ring.peek();
    ASSERT_NE(r, nullptr);
    EXPECT_EQ(r[0], k);
    EXPECT_EQ(r[2], 100 * k);
    ring.pop();
  }
  EXPECT_EQ(ring.peek(), nullptr);
  EXPECT_NE(ring.claim(), nullptr);
}

TEST(RowRing, TwoThreadsPassEveryRowInOrder) {
  teleop::RowRing ring(16, 2);
  constexpr long kRows = 200000;
  long dropped = 0;
  std::thread producer([&] {
    for (long k = 0; k < kRows; ++k) {
      double* r;
      while (!(r = ring.claim())) {
        ++dropped;  // counted, then retried here so that every row gets through
        std::this_thread::yield();
      }
      r[0] = static_cast<double>(k);
      r[1] = static_cast<double>(k) * 0.5;
      ring.publish();
    }
  });
  long next = 0;
  while (next < kRows) {
    if (const double* r = ring.peek()) {
      ASSERT_EQ(r[0], static_cast<double>(next));
      ASSERT_EQ(r[1], static_cast<double>(next) * 0.5);
      ring.pop();
      ++next;
    }
  }
  producer.join();
  EXPECT_EQ(next, kRows);
}

/// The robot and a controller engaged at the ready pose, with a scenario's samples.
struct Rig {
  sim::RobotContext ctx = sim::load_robot(std::string(ULNA_MODEL_DIR) + "/scene.xml");
  sim::SimRobot robot{[&] {
    sim::SimRobotOptions o;
    o.model_path = ctx.model_path;
    return o;
  }()};
  Session session;
  OperatorSlots slots;
  std::size_t next = 0;
  explicit Rig(const char* scenario) : session(make_scenario(scenario, ctx.arms)) {
    robot.set_joint_positions(ctx.pose("ready"));
  }
  /// The cycle as the run loop hands it to the recorder (after ctl's step).
  teleop::CycleRecord record(const control::Controller& ctl, std::span<const double> effort, std::span<const double> tau) {
    return teleop::CycleRecord::of(robot, robot.data(), effort, tau, ctl);
  }
  void deliver() {
    while (next < session.events.size() && session.events[next].t <= robot.time() + 1e-12) {
      const auto& e = session.events[next++];
      if (e.type == OperatorEvent::Type::kTracker) slots.tracker[e.side].write(e.tracker);
      if (e.type == OperatorEvent::Type::kGlove) slots.glove[e.side].write(e.glove);
    }
  }
};

// The replay's torque laws are the cycle's: the same commands at the same state give the same
// torques, to the bit, on every joint, with either gains.
TEST(Follow, GivesTheCyclesTorquesForItsCommands) {
  for (const auto gains : {control::Gains::kScheduled, control::Gains::kFixed}) {
    Rig rig("grasp");
    control::ControlConfig cfg;
    cfg.torque.gains = gains;
    control::Controller ctl(cfg, rig.ctx.control_setup()), replay(cfg, rig.ctx.control_setup());
    ctl.reset(rig.robot.joint_positions(), rig.robot.time());
    replay.reset(rig.robot.joint_positions(), rig.robot.time());
    const std::size_t n = rig.robot.info().joints.size();
    std::vector<double> tau(n), tau_replay(n);
    long differ = 0, moving = 0;
    for (int k = 0; k < 4000; ++k) {
      rig.deliver();
      const double t = rig.robot.time();
      ctl.step(t, rig.robot.joint_positions(), rig.robot.joint_velocities(), rig.robot.touch(), rig.slots, tau);
      replay.follow(t, rig.robot.joint_positions(), rig.robot.joint_velocities(), ctl.commands(), ctl.command_velocities(),
                    ctl.command_accelerations(), tau_replay);
      for (std::size_t i = 0; i < n; ++i) differ += tau[i] != tau_replay[i] ? 1 : 0;
      moving += ctl.command_velocities()[rig.ctx.control_setup().joints[0][kElbow]] != 0.0 ? 1 : 0;
      rig.robot.command_torques(tau);
      rig.robot.step();
    }
    EXPECT_EQ(differ, 0);
    EXPECT_GT(moving, 100) << "the arm moved: the laws ran on changing commands";
    EXPECT_EQ(replay.counters().nan_commands, 0);
  }
}

// A command the replay is given that is not finite never becomes a torque: the side holds.
TEST(Follow, HoldsOnANonFiniteCommand) {
  Rig rig("reach");
  control::Controller ctl(control::ControlConfig{}, rig.ctx.control_setup());
  ctl.reset(rig.robot.joint_positions(), rig.robot.time());
  const std::size_t n = rig.robot.info().joints.size();
  std::vector<double> q(rig.robot.joint_positions().begin(), rig.robot.joint_positions().end()), zero(n, 0.0), tau(n);
  q[rig.ctx.control_setup().joints[0][kElbow]] = std::nan("");
  ctl.follow(rig.robot.time(), rig.robot.joint_positions(), rig.robot.joint_velocities(), q, zero, zero, tau);
  for (double t : tau) EXPECT_TRUE(std::isfinite(t));
  EXPECT_GT(ctl.counters().command_faults, 0);
}

// The cycle's hand-off allocates nothing on the cycle's thread (the writer thread beside it may).
TEST(EpisodeRecorder, TheCyclesHandOffAllocatesNothing) {
  Rig rig("cross-arms");
  control::Controller ctl(control::ControlConfig{}, rig.ctx.control_setup());
  ctl.reset(rig.robot.joint_positions(), rig.robot.time());
  teleop::EpisodeOptions eo;
  eo.path = scratch("handoff.hdf5").string();
  eo.images = false;  // EGL is not the point here
  teleop::EpisodeRecorder rec(eo, rig.robot.model(), rig.ctx, 0.001, teleop::EpisodeMeta{});
  const std::size_t n = rig.robot.info().joints.size();
  std::vector<double> tau(n), effort(n);
  TrackerSample tr{};
  long allocations = 0;
  for (int k = 0; k < 3000; ++k) {
    rig.deliver();
    effort = tau;
    ctl.step(rig.robot.time(), rig.robot.joint_positions(), rig.robot.joint_velocities(), rig.robot.touch(), rig.slots, tau);
    teleop::CycleRecord c = rig.record(ctl, effort, tau);
    c.tracker = {&tr, nullptr};
    Eigen::internal::set_is_malloc_allowed(false);
    const long before = test::thread_allocations();
    rec.on_cycle(c);
    allocations += test::thread_allocations() - before;
    Eigen::internal::set_is_malloc_allowed(true);
    rig.robot.command_torques(tau);
    rig.robot.step();
  }
  const auto r = rec.close();
  EXPECT_EQ(allocations, 0);
  EXPECT_EQ(r["steps"].get<long>() + r["dropped_steps"].get<long>(), 150);  // 3 s at 50 Hz: each step written or counted
  EXPECT_EQ(r["control_rows"].get<long>() + r["dropped_control_rows"].get<long>(), 3000);
  const episode::EpisodeFile ef(eo.path);
  EXPECT_TRUE(ef.info().complete);
  EXPECT_EQ(ef.info().steps, static_cast<std::uint64_t>(r["steps"].get<long>()));
  EXPECT_FALSE(ef.info().images);
}

TEST(EpisodeRecorder, RefusesARateTheControlRateDoesNotDivide) {
  Rig rig("reach");
  teleop::EpisodeOptions eo;
  eo.path = scratch("rate.hdf5").string();
  eo.images = false;
  eo.rate = 30.0;  // 1000 / 30 is not whole
  try {
    teleop::EpisodeRecorder rec(eo, rig.robot.model(), rig.ctx, 0.001, {});
    FAIL() << "accepted 30 Hz";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("rate.hdf5"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("whole number"), std::string::npos) << e.what();
  }
}

/// The reader's error for a file, or "" if it opened.
std::string open_error(const fs::path& p) {
  try {
    episode::EpisodeFile f(p.string());
    return "";
  } catch (const std::runtime_error& e) {
    return e.what();
  }
}

TEST(EpisodeFile, NamesTheFileAndTheProblem) {
  EXPECT_NE(open_error(scratch("missing.hdf5")).find("no such file"), std::string::npos);
  const fs::path text = scratch("text.hdf5");
  std::ofstream(text) << "not HDF5\n";
  EXPECT_NE(open_error(text).find("text.hdf5: not an HDF5 file"), std::string::npos) << open_error(text);

  // HDF5, but not an episode; then an episode whose datasets disagree
  h5::quiet_errors();
  const fs::path bare = scratch("bare.hdf5");
  { h5::Handle f(H5Fcreate(bare.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT)); }
  EXPECT_NE(open_error(bare).find("rate_hz"), std::string::npos) << open_error(bare);
  const fs::path odd = scratch("odd.hdf5");
  {
    h5::Handle f(H5Fcreate(odd.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT));
    h5::write_attr(f.get(), "rate_hz", 50.0);
    h5::Handle g = h5::create_group(f.get(), "/observations");
    std::vector<double> z(10 * 3, 0.0);
    h5::Growing ts(f.get(), episode::layout::kTimestamps, H5T_NATIVE_DOUBLE, {}, 4, 0);
    ts.append(z.data(), 10);
    for (const char* name : {episode::layout::kQpos, episode::layout::kQvel, episode::layout::kEffort}) {
      h5::Growing d(f.get(), name, H5T_NATIVE_DOUBLE, {3}, 4, 0);
      d.append(z.data(), 10);
    }
    h5::Growing a(f.get(), episode::layout::kAction, H5T_NATIVE_DOUBLE, {3}, 4, 0);
    a.append(z.data(), 7);  // three rows short
  }
  const std::string why = open_error(odd);
  EXPECT_NE(why.find("odd.hdf5: /action: 7 rows, /timestamps has 10"), std::string::npos) << why;
}

// A damaged file (an episode cut at random lengths, bytes flipped) gives an error or opens;
// it never crashes the reader or asks for memory it does not bound.
/// A 500-cycle episode without images (the bytes of the file), for damaging.
std::string whole_episode_bytes() {
  Rig rig("reach");
  teleop::EpisodeOptions eo;
  eo.path = scratch("whole.hdf5").string();
  eo.images = false;
  {
    control::Controller ctl(control::ControlConfig{}, rig.ctx.control_setup());
    ctl.reset(rig.robot.joint_positions(), rig.robot.time());
    teleop::EpisodeRecorder rec(eo, rig.robot.model(), rig.ctx, 0.001, {});
    const std::size_t n = rig.robot.info().joints.size();
    std::vector<double> tau(n);
    for (int k = 0; k < 500; ++k) {
      rig.deliver();
      ctl.step(rig.robot.time(), rig.robot.joint_positions(), rig.robot.joint_velocities(), rig.robot.touch(), rig.slots, tau);
      const teleop::CycleRecord c = rig.record(ctl, tau, tau);
      rec.wait_for_room();
      rec.on_cycle(c);
      rig.robot.command_torques(tau);
      rig.robot.step();
    }
    rec.close();
  }
  std::ifstream in(eo.path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

/// 100 damaged copies of the file, each made by `damage`: every one opens or is refused with a
/// message naming the file (once), none crashes the reader.
template <class Damage>
void damaged_copies_open_or_are_refused(const char* what, Damage damage) {
  const std::string bytes = whole_episode_bytes();
  ASSERT_GT(bytes.size(), 4096u);
  std::mt19937 rng(7);
  int opened = 0, refused = 0, crashed = 0;
  for (int trial = 0; trial < 100; ++trial) {
    std::string b = bytes;
    damage(b, rng);
    const fs::path p = scratch("damaged.hdf5");
    std::ofstream(p, std::ios::binary) << b;
    try {
      episode::EpisodeFile f(p.string());
      if (f.info().steps > 0) (void)f.rows(episode::layout::kQpos, 0, f.info().steps);
      ++opened;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("damaged.hdf5"), std::string::npos) << e.what();
      EXPECT_EQ(std::string(e.what()).find(p.string() + ": " + p.string()), std::string::npos) << "named twice: " << e.what();
      ++refused;
      crashed += std::string(e.what()).find("crashed") != std::string::npos ? 1 : 0;
    }
  }
  EXPECT_EQ(opened + refused, 100);
  EXPECT_GT(refused, 0);
  std::fprintf(stderr, "%s files: %d opened, %d refused (%d of them by crashing HDF5 in the probe)\n", what, opened, refused,
               crashed);
}

TEST(EpisodeFile, SurvivesTruncatedFiles) {
  damaged_copies_open_or_are_refused("truncated", [](std::string& b, std::mt19937& rng) {
    b.resize(std::uniform_int_distribution<std::size_t>(0, b.size() - 1)(rng));
  });
}

TEST(EpisodeFile, SurvivesDamagedBytes) {
  damaged_copies_open_or_are_refused("damaged", [](std::string& b, std::mt19937& rng) {
    for (int k = 0; k < 8; ++k) b[std::uniform_int_distribution<std::size_t>(0, b.size() - 1)(rng)] ^= 0x5a;
  });
}

// Other robots' episodes: H1 (arms of four joints, no hands, no touch sensors) and G1 (its
// own hands) record and replay to the recorded joints, through the same laws.
TEST(EpisodeReplay, ReproducesOtherRobotsRuns) {
  for (const char* model : {"unitree_h1", "unitree_g1"}) {
    teleop::RunOptions o;
    o.model = std::string(ULNA_MODEL_DIR) + "/" + model + "/scene.xml";
    o.scenario = "cross-arms";
    o.duration = 3.0;
    o.episode.path = scratch(std::string(model) + ".hdf5").string();
    o.episode.images = false;
    const teleop::RunReport report = teleop::run(o);
    EXPECT_EQ(report.section("episode")["steps"].get<long>(), 150) << model;
    teleop::ReplayOptions ro;
    ro.path = o.episode.path;
    const auto r = teleop::replay_episode(ro);
    EXPECT_TRUE(r["model_matches"].get<bool>()) << model;
    EXPECT_LE(r["max_qpos_deviation_rad"].get<double>(), 1e-6) << model;
    EXPECT_EQ(r["steps_compared"].get<long>(), 150) << model;
  }
}

// --- every dataset and attribute of the layout checked (docs/episodes.md, "What the reader
// checks"): a valid episode, then one copy of it per class of invalid content

/// A one-second episode of the reach scenario, without images (recorded once).
const fs::path& valid_episode() {
  static const fs::path p = [] {
    teleop::RunOptions o;
    o.scenario = "reach";
    o.duration = 1.0;
    o.episode.path = scratch("valid.hdf5").string();
    o.episode.images = false;
    teleop::run(o);
    return fs::path(o.episode.path);
  }();
  return p;
}

/// A copy of the valid episode changed by `edit` (the file open read-write).
fs::path edited(const std::string& name, const std::function<void(hid_t)>& edit) {
  const fs::path p = scratch(name + ".hdf5");
  fs::copy_file(valid_episode(), p, fs::copy_options::overwrite_existing);
  h5::quiet_errors();
  h5::Handle f(H5Fopen(p.c_str(), H5F_ACC_RDWR, H5P_DEFAULT));
  EXPECT_TRUE(f) << p;
  edit(f.get());
  return p;
}

/// Rewrites a numeric dataset's values through `change` (all of its rows, as doubles).
void change_values(hid_t f, const char* name, const std::function<void(std::vector<double>&, std::size_t row)>& change) {
  h5::Handle ds(H5Dopen2(f, name, H5P_DEFAULT));
  ASSERT_TRUE(ds) << name;
  const auto d = h5::dims(ds.get());
  std::vector<double> v;
  h5::read_rows(ds.get(), 0, d[0], v);
  change(v, d[0] ? v.size() / d[0] : 0);
  ASSERT_GE(H5Dwrite(ds.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), 0) << name;
}

/// Replaces /ulna/report by one scalar string.
void write_report(hid_t f, const std::string& text) {
  ASSERT_GE(H5Ldelete(f, episode::layout::kReport, H5P_DEFAULT), 0);
  const h5::Handle type = h5::string_type();
  const h5::Handle space(H5Screate(H5S_SCALAR));
  h5::Handle ds(H5Dcreate2(f, episode::layout::kReport, type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
  const char* p = text.c_str();
  ASSERT_GE(H5Dwrite(ds.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, &p), 0);
}

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
namespace L = episode::layout;

struct InvalidCase {
  const char* name;
  std::function<void(hid_t)> edit;
  const char* error;  ///< what the reader's message must say (after "FILE: ")
};

const std::vector<InvalidCase>& invalid_cases() {
  static const std::vector<InvalidCase> cases = {
      {"qpos-strings",
       [](hid_t f) {
         const auto n = h5::dims(h5::Handle(H5Dopen2(f, L::kQpos, H5P_DEFAULT)).get());
         H5Ldelete(f, L::kQpos, H5P_DEFAULT);
         h5::Handle t(H5Tcopy(H5T_C_S1));
         H5Tset_size(t.get(), 8);
         h5::Handle space(H5Screate_simple(2, n.data(), nullptr));
         std::vector<char> text(n[0] * n[1] * 8, 'x');
         h5::Handle ds(H5Dcreate2(f, L::kQpos, t.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
         H5Dwrite(ds.get(), t.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, text.data());
       },
       "/observations/qpos: string, expected floating-point numbers"},
      {"qpos-nan", [](hid_t f) { change_values(f, L::kQpos, [](auto& v, std::size_t) { std::fill(v.begin(), v.end(), kNaN); }); },
       "/observations/qpos: row 0, column 0 (right_shoulder_pitch): nan, expected a finite value"},
      {"timestamp-nan", [](hid_t f) { change_values(f, L::kTimestamps, [](auto& v, std::size_t) { v[3] = kNaN; }); },
       "/timestamps: row 3: nan, expected a finite value"},
      {"timestamps-reversed",
       [](hid_t f) { change_values(f, L::kTimestamps, [](auto& v, std::size_t) { std::reverse(v.begin(), v.end()); }); },
       "/timestamps: row 1: "},
      {"control-t-backwards",
       [](hid_t f) { change_values(f, L::kControlT, [](auto& v, std::size_t) { v[500] = v[499] - 1e-3; }); },
       "/ulna/control/t: row 500: "},
      {"rows-1e10",
       [](hid_t f) {
         h5::Handle ds(H5Dopen2(f, L::kControlT, H5P_DEFAULT));
         const hsize_t rows = 10'000'000'000ULL;
         H5Dset_extent(ds.get(), &rows);
       },
       "/ulna/control/t: declares 10000000 chunks, more than a file of"},
      {"rate-1e308", [](hid_t f) { h5::write_attr(f, "rate_hz", 1e308); }, "attribute rate_hz: 1e+308, expected a rate"},
      {"rate-string", [](hid_t f) { h5::write_attr(f, "rate_hz", std::string("50")); },
       "attribute rate_hz: a string, expected numbers"},
      {"period-zero", [](hid_t f) { h5::write_attr(f, "control_period_s", 0.0); },
       "attribute control_period_s: 0, expected a period"},
      {"period-not-whole", [](hid_t f) { h5::write_attr(f, "control_period_s", 0.0015); },
       "attributes rate_hz and control_period_s: a step rate of 50 Hz is not the control rate"},
      {"joint-names-not-utf8",
       [](hid_t f) {
         std::vector<std::string> names;
         h5::read_attr(f, "joint_names", names, 4096, 256);
         names[2] = "\xff\xfe";
         h5::write_attr(f, "joint_names", names);
       },
       "attribute joint_names: name 2: not valid UTF-8"},
      {"joint-names-too-few",
       [](hid_t f) {
         h5::write_attr(f, "joint_names", std::vector<std::string>{"a", "b"});
       },
       "attribute joint_names: 2 names for "},
      {"joint-names-absent", [](hid_t f) { H5Adelete(f, "joint_names"); }, "no attribute joint_names"},
      {"scenario-too-long", [](hid_t f) { h5::write_attr(f, "scenario", std::string(5000, 'a')); },
       "attribute scenario: 5000 bytes, at most 4096 expected"},
      {"control-config-not-json", [](hid_t f) { h5::write_attr(f, "control_config", std::string("{\"gains\": ")); },
       "attribute control_config: malformed JSON"},
      {"complete-2", [](hid_t f) { h5::write_attr(f, "complete", 2L); }, "attribute complete: 2, expected a boolean"},
      {"ended-unknown", [](hid_t f) { h5::write_attr(f, "ended", std::string("sideways")); },
       "attribute ended: 'sideways', expected input_done, interrupted, fault or error"},
      {"steps-declared", [](hid_t f) { h5::write_attr(f, "steps", 10'000'000'000L); },
       "attribute steps: 10000000000, /timestamps has 50 rows"},
      {"dropped-negative", [](hid_t f) { h5::write_attr(f, "dropped_steps", -1.0); },
       "attribute dropped_steps: -1, expected a count"},
      {"action-nan",
       [](hid_t f) { change_values(f, L::kAction, [](auto& v, std::size_t) { std::fill(v.begin(), v.end(), kNaN); }); },
       "/action: row 0, column 0 (right_shoulder_pitch): nan"},
      {"action-huge", [](hid_t f) { change_values(f, L::kAction, [](auto& v, std::size_t row) { v[10 * row + 1] = 1e300; }); },
       "/action: row 10, column 1 (right_shoulder_roll): 1.0000000000000001e+300"},
      {"start-state-1e300",
       [](hid_t f) { change_values(f, L::kMjQpos, [](auto& v, std::size_t) { std::fill(v.begin(), v.end(), 1e300); }); },
       "/observations/mujoco/qpos: row 0, column 0: 1.0000000000000001e+300"},
      {"start-state-part-nan", [](hid_t f) { change_values(f, L::kMjQpos, [](auto& v, std::size_t) { v[1] = kNaN; }); },
       "/observations/mujoco/qpos: row 0: some values NaN, expected all or none"},
      {"v-cmd-part-nan", [](hid_t f) { change_values(f, L::kControlV, [](auto& v, std::size_t) { v[7] = kNaN; }); },
       "/ulna/control/v_cmd: row 0: values both NaN and known"},
      {"tau-inf", [](hid_t f) { change_values(f, L::kControlTau, [](auto& v, std::size_t) { v[5] = INFINITY; }); },
       "/ulna/control/tau: row 0, column 5"},
      {"mode-7",
       [](hid_t f) {
         h5::Handle ds(H5Dopen2(f, L::kMode, H5P_DEFAULT));
         const auto d = h5::dims(ds.get());
         std::vector<std::int8_t> m(d[0] * 2, 7);
         H5Dwrite(ds.get(), H5T_NATIVE_INT8, H5S_ALL, H5S_ALL, H5P_DEFAULT, m.data());
       },
       "/observations/mode: row 0, column 0: 7, expected a finite value in [-1, 3]"},
      {"avoidance-2", [](hid_t f) { change_values(f, L::kAvoidance, [](auto& v, std::size_t) { v[0] = 2.0; }); },
       "/observations/avoidance_scale: row 0, column 0: 2, expected a finite value in [0, 1]"},
      {"tracker-wrong-shape",
       [](hid_t f) {
         H5Ldelete(f, L::kTrackerPose, H5P_DEFAULT);
         h5::Growing g(f, L::kTrackerPose, H5T_NATIVE_DOUBLE, {2, 6}, 64, 0);
         std::vector<double> z(50 * 12, 0.0);
         g.append(z.data(), 50);
       },
       "/observations/tracker_pose: axis 2 of 6, expected 7"},
      {"report-not-a-string",
       [](hid_t f) {
         H5Ldelete(f, L::kReport, H5P_DEFAULT);
         h5::Growing g(f, L::kReport, H5T_NATIVE_DOUBLE, {}, 4, 0);
       },
       "/ulna/report: expected a scalar string"},
  };
  return cases;
}

TEST(EpisodeFile, ReadsTheValidEpisode) {
  const std::string why = open_error(valid_episode());
  EXPECT_EQ(why, "");
  const episode::EpisodeFile f(valid_episode().string());
  EXPECT_TRUE(f.info().complete);
  EXPECT_EQ(f.info().steps, 50u);
  EXPECT_EQ(f.info().control_rows, 1000u);
  EXPECT_TRUE(f.report().is_object());
}

TEST(EpisodeFile, RefusesEveryClassOfInvalidContent) {
  for (const InvalidCase& c : invalid_cases()) {
    const fs::path p = edited(c.name, c.edit);
    const std::string why = open_error(p);
    EXPECT_NE(why.find(p.string() + ": " + c.error), std::string::npos) << c.name << ": " << (why.empty() ? "opened" : why);
  }
}

// the run's report is read on demand (inspect, replay): a JSON document like any other of
// ulna, at most 64 MiB (io::kMaxJsonFileBytes), an object
TEST(EpisodeFile, RefusesAReportThatIsNotOneBoundedObject) {
  const struct {
    const char* name;
    std::string text;
    const char* error;
  } cases[] = {{"report-array", "[]", "/ulna/report: array, expected a run report"},
               {"report-syntax", "{\"a\": ", "/ulna/report: malformed JSON"},
               {"report-deep", std::string(100, '[') + std::string(100, ']'), "/ulna/report: nested deeper than 64"},
               {"report-65MiB", "{\"a\": \"" + std::string(65u << 20, 'x') + "\"}",
                "/ulna/report: 68157449 bytes, at most 67108864 expected"}};
  for (const auto& c : cases) {
    const fs::path p = edited(c.name, [&](hid_t f) { write_report(f, c.text); });
    try {
      const episode::EpisodeFile ef(p.string());
      (void)ef.report();
      ADD_FAILURE() << c.name << ": read";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(p.string() + ": " + c.error), std::string::npos) << c.name << ": " << e.what();
    }
  }
}

// replay reads through the same reader: non-finite actions or start states are refused
// before the simulation starts (never a deviation of NaN)
TEST(EpisodeReplay, RefusesNonFiniteActionsAndStartStates) {
  for (const char* name : {"action-nan", "start-state-1e300", "v-cmd-part-nan"}) {
    const auto& cases = invalid_cases();
    const auto c = std::find_if(cases.begin(), cases.end(), [&](const InvalidCase& x) { return std::string(x.name) == name; });
    ASSERT_NE(c, cases.end());
    teleop::ReplayOptions ro;
    ro.path = edited(std::string("replay-") + name, c->edit).string();
    for (const char* source : {"control", "steps"}) {
      ro.source = source;
      try {
        (void)teleop::replay_episode(ro);
        ADD_FAILURE() << name << " replayed from " << source;
      } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find(ro.path + ": " + c->error), std::string::npos) << name << ": " << e.what();
      }
    }
  }
}

// a video cut short (a damaged image chunk, an encoder error) leaves no file under the name asked for
TEST(VideoWriter, LeavesNoFileUnlessFinished) {
  const fs::path out = scratch("cut.mp4"), partial = scratch("cut.mp4.partial");
  std::vector<std::uint8_t> frame(3 * 64 * 48, 128);
  {
    episode::VideoWriter v(out.string(), 64, 48, 50.0);
    v.add(frame.data());
    EXPECT_TRUE(fs::exists(partial));
  }  // an error's unwinding: no finish()
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(partial));
  {
    episode::VideoWriter v(out.string(), 64, 48, 50.0);
    v.add(frame.data());
    v.finish();
  }
  EXPECT_GT(fs::file_size(out), 0u);
  EXPECT_FALSE(fs::exists(partial));
}

TEST(RunReport, AnythingButARunReportIsRefused) {
  for (const char* text : {"[]", "3", "\"run\""}) {  // not an object: refused as it is read
    EXPECT_THROW((void)teleop::run_report_from_json(nlohmann::json::parse(text)), std::invalid_argument) << text;
  }
  for (const char* text : {"{}", "{\"x\": 1}"}) {  // an object without a run report's fields
    const teleop::RunReport r = teleop::run_report_from_json(nlohmann::json::parse(text));
    EXPECT_NE(teleop::run_report_problem(r), "") << text;
    EXPECT_THROW((void)teleop::report_html(r), std::invalid_argument) << text;
  }
  EXPECT_EQ(teleop::run_report_problem(teleop::run_report_from_json(nlohmann::json{{"duration_s", 1.0}})), "");
}

}  // namespace
}  // namespace ulna

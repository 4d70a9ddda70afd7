// ulna — an episode file's schema (docs/episodes.md): its datasets' names, and one table,
// kDatasets, of what each is (its rate, type, row shape, units, whether a reader requires it,
// what its values must be). The writer (src/taps/episode_recorder.cpp) makes each dataset from
// it, the reader (src/episode/episode_file.cpp) checks each against it, and a test holds
// docs/episodes.md's table to it (tests/docs/test_episode_schema.cpp).
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string_view>

namespace ulna::episode::layout {

inline constexpr const char* kFormat = "ulna-episode-1 (ALOHA/ACT layout)";

inline constexpr const char* kTimestamps = "/timestamps";                   // (T) [s]
inline constexpr const char* kAction = "/action";                           // (T, n) [rad]
inline constexpr const char* kQpos = "/observations/qpos";                  // (T, n) [rad]
inline constexpr const char* kQvel = "/observations/qvel";                  // (T, n) [rad/s]
inline constexpr const char* kEffort = "/observations/effort";              // (T, n) [N m]
inline constexpr const char* kImageLeft = "/observations/images/left";      // (T, H, W, 3) uint8
inline constexpr const char* kImageRight = "/observations/images/right";    // (T, H, W, 3) uint8
inline constexpr const char* kTarget = "/observations/target";              // (T, n) [rad]
inline constexpr const char* kTrackerPose = "/observations/tracker_pose";   // (T, 2, 7)
inline constexpr const char* kTrackerTime = "/observations/tracker_time";   // (T, 2) [s]
inline constexpr const char* kGlove = "/observations/glove";                // (T, 2, 22) [rad]
inline constexpr const char* kGloveTime = "/observations/glove_time";       // (T, 2) [s]
inline constexpr const char* kTouch = "/observations/touch";                // (T, n_touch) [N]
inline constexpr const char* kFeedback = "/observations/force_feedback";    // (T, 2, 5) [N]
inline constexpr const char* kMinDistance = "/observations/min_distance";   // (T, categories) [m]
inline constexpr const char* kAvoidance = "/observations/avoidance_scale";  // (T, 2)
inline constexpr const char* kMode = "/observations/mode";                  // (T, 2) int8
inline constexpr const char* kMjQpos = "/observations/mujoco/qpos";         // (T, nq)
inline constexpr const char* kMjQvel = "/observations/mujoco/qvel";         // (T, nv)
inline constexpr const char* kControlT = "/ulna/control/t";                 // (Tc) [s], the control rate
inline constexpr const char* kControlQ = "/ulna/control/q_cmd";             // (Tc, n) [rad]
inline constexpr const char* kControlV = "/ulna/control/v_cmd";             // (Tc, n) [rad/s]
inline constexpr const char* kControlA = "/ulna/control/a_cmd";             // (Tc, n) [rad/s^2]
inline constexpr const char* kControlTau = "/ulna/control/tau";             // (Tc, n) [N m]
inline constexpr const char* kReport = "/ulna/report";                      // scalar string: the run report (JSON)

inline constexpr int kPoseFields = 7;          // x, y, z, qw, qx, qy, qz
inline constexpr int kGloveFields = 22;        // wrist pitch, wrist yaw, the 20 hand joints
inline constexpr int kFingers = 5;             // force_feedback: thumb ... little
inline constexpr int kDistanceCategories = 4;  // min_distance: arm_arm, arm_hand, hand_hand, body

/// How often a dataset gets a row: every step (T rows), every control cycle (Tc), or once.
enum class Rate : std::uint8_t { kStep, kControl, kOnce };
enum class Type : std::uint8_t { kFloat64, kInt8, kUint8, kString };
/// A row dimension: a fixed size (> 0), or one of the episode's own.
enum Dim : int { kJoints = -1, kTouchSensors = -2, kSimQpos = -3, kSimQvel = -4, kHeight = -5, kWidth = -6 };

/// Where NaN stands for "not known" in a dataset (the recorder node's unknowns, a tracker
/// before its first sample); anything else non-finite is refused.
enum class Unknown : std::uint8_t {
  kNever,    ///< every value known
  kValue,    ///< any value may be NaN
  kRow,      ///< a row is all NaN (no simulator state) or all known
  kDataset,  ///< the whole dataset NaN (the recorder node's v_cmd, a_cmd) or all known
};

struct Dataset {
  const char* name;
  Rate rate;
  Type type;
  int rank;                ///< row dimensions (after the time axis)
  std::array<int, 3> row;  ///< their sizes (Dim: the episode's)
  const char* units;       ///< the `units` attribute (nullptr: none)
  int deflate;             ///< the writer's compression level (-1: the episode's option)
  bool required;           ///< a reader refuses a file without it
  double lo, hi;           ///< the values within [lo, hi] (or NaN where `unknown` allows)
  Unknown unknown;
  int increasing;  ///< time stamps, row after row: 1 never going back, 2 strictly increasing
  bool per_joint;  ///< a column per joint (its `names` the episode's joint_names)
};

inline constexpr double kAnyTime = 1e10;  // [s]: any robot or epoch time
inline constexpr double kPosition = 1e4;  // [rad] or [m]: a joint's or tracker's position
inline constexpr double kVelocity = 1e6;  // [rad/s] or [m/s]
inline constexpr double kAccel = 1e9;     // [rad/s^2]
inline constexpr double kForce = 1e7;     // [N m] or [N]
inline constexpr double kInf = std::numeric_limits<double>::infinity();

using enum Rate;
using enum Type;
using enum Unknown;
// clang-format off
inline constexpr Dataset kDatasets[] = {
//  name           rate      type      rank row                              units                    deflate req   lo          hi          unknown   incr per_joint
  {kTimestamps,   kStep,    kFloat64, 0, {},                                "s",                     0,  true,  -kAnyTime,  kAnyTime,  kNever,   2, false},
  {kQpos,         kStep,    kFloat64, 1, {kJoints},                         "rad",                   0,  true,  -kPosition, kPosition, kNever,   0, true},
  {kQvel,         kStep,    kFloat64, 1, {kJoints},                         "rad/s",                 0,  true,  -kVelocity, kVelocity, kNever,   0, true},
  {kAction,       kStep,    kFloat64, 1, {kJoints},                         "rad",                   0,  true,  -kPosition, kPosition, kNever,   0, true},
  {kEffort,       kStep,    kFloat64, 1, {kJoints},                         "N m",                   0,  true,  -kForce,    kForce,    kValue,   0, true},
  {kTarget,       kStep,    kFloat64, 1, {kJoints},                         "rad",                   0,  false, -kPosition, kPosition, kValue,   0, true},
  {kTrackerPose,  kStep,    kFloat64, 2, {2, kPoseFields},                  "m, quaternion",         0,  false, -kPosition, kPosition, kValue,   0, false},
  {kTrackerTime,  kStep,    kFloat64, 1, {2},                               "s",                     0,  false, -kAnyTime,  kAnyTime,  kValue,   0, false},
  {kGlove,        kStep,    kFloat64, 2, {2, kGloveFields},                 "rad",                   0,  false, -kPosition, kPosition, kValue,   0, false},
  {kGloveTime,    kStep,    kFloat64, 1, {2},                               "s",                     0,  false, -kAnyTime,  kAnyTime,  kValue,   0, false},
  {kTouch,        kStep,    kFloat64, 1, {kTouchSensors},                   "N",                     0,  false, -kForce,    kForce,    kValue,   0, false},
  {kFeedback,     kStep,    kFloat64, 2, {2, kFingers},                     "N",                     0,  false, -kForce,    kForce,    kValue,   0, false},
  {kMinDistance,  kStep,    kFloat64, 1, {kDistanceCategories},             "m",                     0,  false, -kPosition, kInf,      kValue,   0, false},  // +inf: no pair of that category
  {kAvoidance,    kStep,    kFloat64, 1, {2},                               "1 (1 free, 0 stopped)", 0,  false, 0.0,        1.0,       kValue,   0, false},
  {kMode,         kStep,    kInt8,    1, {2},                               nullptr,                 0,  false, -1.0,       3.0,       kNever,   0, false},  // -1 unknown (the recorder node), 0..3 mode_names
  {kMjQpos,       kStep,    kFloat64, 1, {kSimQpos},                        nullptr,                 0,  false, -kPosition, kPosition, kRow,     0, false},
  {kMjQvel,       kStep,    kFloat64, 1, {kSimQvel},                        nullptr,                 0,  false, -kVelocity, kVelocity, kRow,     0, false},
  {kImageLeft,    kStep,    kUint8,   3, {kHeight, kWidth, 3},              nullptr,                 -1, false, 0.0,        255.0,     kNever,   0, false},
  {kImageRight,   kStep,    kUint8,   3, {kHeight, kWidth, 3},              nullptr,                 -1, false, 0.0,        255.0,     kNever,   0, false},
  // a recorder node's cycle is a command and the state it was computed from: a control node
  // cycling again before a new state arrived repeats that state's time
  {kControlT,     kControl, kFloat64, 0, {},                                "s",                     0,  false, -kAnyTime,  kAnyTime,  kNever,   1, false},
  {kControlQ,     kControl, kFloat64, 1, {kJoints},                         "rad",                   1,  false, -kPosition, kPosition, kNever,   0, true},
  {kControlV,     kControl, kFloat64, 1, {kJoints},                         "rad/s",                 1,  false, -kVelocity, kVelocity, kDataset, 0, true},
  {kControlA,     kControl, kFloat64, 1, {kJoints},                         "rad/s^2",               1,  false, -kAccel,    kAccel,    kDataset, 0, true},
  {kControlTau,   kControl, kFloat64, 1, {kJoints},                         "N m",                   1,  false, -kForce,    kForce,    kValue,   0, true},
  {kReport,       kOnce,    kString,  0, {},                                nullptr,                 0,  false, 0.0,        0.0,       kNever,   0, false},
};
// clang-format on

/// The schema's entry of a dataset (its name one of the constants above); throws when it has none.
constexpr const Dataset& dataset(std::string_view name) {
  for (const Dataset& d : kDatasets) {
    if (name == d.name) return d;
  }
  throw std::invalid_argument("not a dataset of the episode schema");
}

}  // namespace ulna::episode::layout

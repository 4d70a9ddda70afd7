// ulna — the names of an episode file's datasets (docs/episodes.md), shared by the writer
// (src/taps/episode_recorder.cpp) and the reader (src/episode/episode_file.cpp).
#pragma once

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

}  // namespace ulna::episode::layout

// ulna — a run recorded as a demonstration episode for robot learning: one HDF5 file in the
// ALOHA / ACT layout (docs/episodes.md), at a fixed step rate, with the stereo camera's
// images, written by a thread of its own.
//
//   control cycle ──on_cycle()──▶ two bounded queues (RowRing: allocated up front) ──▶ render
//   thread: the step's stereo pair from the step's MuJoCo state ──▶ (4 steps in flight) ──▶
//   HDF5 thread: appends, compresses, flushes every 0.5 s of episode time
//
// on_cycle() never allocates, locks or waits (a full queue drops the row and counts it),
// except in a headless run (block_when_full): simulated time then waits for the writer, so
// nothing is dropped. The file carries the root attribute `complete`: FALSE until the episode
// is closed, TRUE after; a run killed mid-episode leaves a readable file (complete = FALSE) up
// to its last flush.
#pragma once

#include <array>
#include <limits>
#include <future>
#include <atomic>
#include <memory>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include <mujoco/mujoco.h>
#include <nlohmann/json.hpp>

#include "teleop/episode_options.hpp"
#include "teleop/row_ring.hpp"
#include "ulna/control/controller.hpp"
#include "ulna/operator_input.hpp"
#include "ulna/robot.hpp"

namespace ulna::sim {
struct RobotContext;
}

namespace ulna::teleop {

/// What the episode's root attributes say about the run (docs/episodes.md).
struct EpisodeMeta {
  std::string source;  ///< the scenario's name or the session file
  bool is_session = false;
  std::string operator_json;  ///< the operator calibration's JSON ("" if none)
  std::string control_json;   ///< the control configuration, as JSON
  bool sim = true;            ///< recorded on the simulated robot
};

/// One control cycle, as the recorder takes it (spans valid during the call; robot order).
/// What the source does not know stays NaN (a mode -1): a recorder node knows the commands'
/// positions and torques but not their velocities, the modes or the per-category distances.
struct CycleRecord {
  static constexpr double kUnknown = std::numeric_limits<double>::quiet_NaN();
  double t = 0.0;                               ///< the robot's time at the cycle (before its step) [s]
  std::span<const double> q, qd;                ///< measured joints [rad], [rad/s]
  std::span<const double> effort;               ///< the torques acting now (the previous cycle's command) [N m]
  std::span<const double> tau;                  ///< the torques this cycle commands [N m]
  std::span<const double> touch;                ///< touch sensors [N]
  std::span<const double> q_cmd, v_cmd, a_cmd;  ///< the shaped command: the action [rad], [rad/s], [rad/s²]
  std::span<const double> target;               ///< the operator's target before shaping [rad]
  std::array<std::array<double, hand::kFingers>, 2> feedback{
      {{kUnknown, kUnknown, kUnknown, kUnknown, kUnknown}, {kUnknown, kUnknown, kUnknown, kUnknown, kUnknown}}};
  std::array<double, 2> avoidance{kUnknown, kUnknown};
  std::array<int, 2> mode{-1, -1};                           ///< control::SideMode, -1 unknown
  std::array<double, geometry::kCategories> min_distance{};  ///< [m]; set all (NaN: unknown)
  std::array<const TrackerSample*, 2> tracker{};             ///< the latest tracker sample received per side (nullptr: none)
  std::array<const GloveSample*, 2> glove{};                 ///< the latest glove sample received per side
  const double* mj_qpos = nullptr;  ///< the whole MuJoCo state (robot and objects): nq, nv values (nullptr: unknown)
  const double* mj_qvel = nullptr;

  CycleRecord() { min_distance.fill(kUnknown); }
  /// A loop's cycle after the controller's step, before the robot's: the robot's state and
  /// time, the torques acting (`effort`) and commanded (`tau`), the controller's part
  /// (from_controller) and the simulator's whole state `d` (nullptr: unknown). No operator samples.
  static CycleRecord of(const Robot& robot, const mjData* d, std::span<const double> effort, std::span<const double> tau,
                        const control::Controller& ctl) noexcept;
  /// The controller's part, after its step: commands, target, feedback, avoidance, modes, the
  /// predicted minimum distances.
  void from_controller(const control::Controller& ctl) noexcept;
};

class EpisodeRecorder {
 public:
  /// Creates the file (datasets empty, attributes written, complete = FALSE), flushes it and
  /// starts the writer thread, which owns its own render context. Throws std::runtime_error
  /// naming the file on any failure (cannot create, no EGL for the images, bad rate).
  EpisodeRecorder(const EpisodeOptions& options, const mjModel* model, const sim::RobotContext& ctx, double control_period,
                  const EpisodeMeta& meta);
  /// If not closed: drains and closes the file, leaving it marked incomplete (errors printed).
  ~EpisodeRecorder();
  EpisodeRecorder(const EpisodeRecorder&) = delete;
  EpisodeRecorder& operator=(const EpisodeRecorder&) = delete;

  /// The control cycle's hand-off: one control-rate row every cycle, one step every
  /// (control rate / rate) cycles. Real-time (see above).
  void on_cycle(const CycleRecord& c) noexcept;
  /// With block_when_full (headless): waits until the next on_cycle() has room in both queues,
  /// so that it drops nothing; call it outside the cycle's timing. Otherwise returns at once.
  void wait_for_room() noexcept;

  /// Drains the queues, writes the last rows, marks the file complete and closes it; returns
  /// the report's "episode" block (path, steps, duration, drops, images, bytes). `ended`: how
  /// the run ended, the root attribute `ended` (input_done, interrupted, fault, error;
  /// docs/episodes.md). Throws std::runtime_error naming the file if the writer failed.
  nlohmann::json close(const nlohmann::json& run_report = nullptr, const std::string& ended = "input_done");

  long dropped_steps() const noexcept { return dropped_steps_.load(std::memory_order_relaxed); }
  long dropped_rows() const noexcept { return dropped_rows_.load(std::memory_order_relaxed); }

 private:
  struct Writer;
  void fill_step(double* row, const CycleRecord& c) const noexcept;
  void write_loop();  ///< the HDF5 thread
  /// Starts the writer thread (which makes its render context) and waits to hear whether it could.
  void start_writer();
  nlohmann::json finish(const nlohmann::json& run_report, bool complete, const std::string& ended = {});

  EpisodeOptions options_;
  long decimation_ = 20;  ///< cycles per step
  long cycle_ = 0;
  double t0_ = 0.0;       ///< the first cycle's time [s]
  long last_step_ = -1;   ///< the index of the last step taken (time since t0_ x rate)
  long max_backlog_ = 0;  ///< the most steps waiting for the writer (the producer's view)
  std::size_t n_ = 0, n_touch_ = 0, nq_ = 0, nv_ = 0;
  std::unique_ptr<RowRing> steps_, rows_;
  std::atomic<long> dropped_steps_{0}, dropped_rows_{0}, waited_{0};
  std::atomic<bool> stop_{false};
  std::unique_ptr<Writer> writer_;
  std::thread thread_;
  bool closed_ = false;
};

/// SHA-256 (hex) of the compiled MuJoCo model (mj_saveModel's bytes): the same for the same
/// model, whatever files it was assembled from.
std::string model_hash(const mjModel* m);

}  // namespace ulna::teleop

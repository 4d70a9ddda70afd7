// ulna — reading an episode file (docs/episodes.md) back: its attributes, shapes and rows,
// checked and bounded before anything is read (a hostile or truncated file gives an error
// naming the file and the dataset, never an allocation the file asks for), then every value
// checked against the layout ("What the reader checks" in docs/episodes.md): a file that
// opens is one whose numbers, times and strings can be used as they are.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "episode/h5.hpp"

namespace ulna::episode {

/// The limits a reader holds a file to.
inline constexpr std::uint64_t kMaxSteps = 100'000'000;  ///< 23 days at 50 Hz
inline constexpr std::uint64_t kMaxJoints = 4096;
inline constexpr std::uint64_t kMaxImageSide = 8192;
inline constexpr std::size_t kMaxNameBytes = 256;   ///< a joint, sensor, camera or side name
inline constexpr std::size_t kMaxTextBytes = 4096;  ///< a path, a scenario's or session's name

struct DatasetInfo {
  std::string path;
  std::vector<std::uint64_t> dims;
  std::string type;  ///< "float64", "uint8", "int8", ...
};

struct EpisodeInfo {
  std::string path;
  bool complete = false;  ///< the writer closed it (FALSE: cut short; holds the steps up to its last flush)
  std::string ended;  ///< how the run ended: input_done, interrupted, fault, error ("": not said, an older file or not closed)
  bool sim = true;
  double rate_hz = 0.0, control_period_s = 0.0;
  std::uint64_t steps = 0;         ///< rows of /timestamps (every per-step dataset is checked to have as many)
  std::uint64_t control_rows = 0;  ///< rows of /ulna/control/t
  double t0 = 0.0, t1 = 0.0;       ///< first and last step's time [s]
  std::vector<std::string> joint_names, touch_names, camera_names;
  bool images = false;
  std::uint64_t image_width = 0, image_height = 0;
  long dropped_steps = -1, dropped_control_rows = -1;
  std::string robot_model, robot_model_name, robot_model_sha256, source, source_kind, ulna_version, created, format;
  std::string operator_calibration, camera_intrinsics, control_config;
  std::vector<DatasetInfo> datasets;
  double duration_s() const noexcept { return steps == 0 ? 0.0 : t1 - t0 + (rate_hz > 0 ? 1.0 / rate_hz : 0.0); }
};

class EpisodeFile {
 public:
  /// Opens and checks the file; throws std::runtime_error "FILE: what is wrong".
  ///
  /// HDF5's own parser (libhdf5 1.10) can crash on a damaged file (a segmentation fault on
  /// flipped bytes, found by tests/episode/test_episode.cpp). So the file is first opened, its
  /// attributes, shapes and every per-step numeric dataset read, and the first and last images
  /// decoded, in a child process (`probe`, on by default): a crash there becomes this error,
  /// "FILE: damaged: ...", and the caller never runs the parser on it.
  explicit EpisodeFile(const std::string& path, bool probe = true);
  const EpisodeInfo& info() const noexcept { return info_; }

  /// Rows [first, first + count) of a numeric dataset (layout.hpp's names), as doubles.
  std::vector<double> rows(const char* dataset, std::uint64_t first, std::uint64_t count) const;
  /// The whole dataset.
  std::vector<double> all(const char* dataset) const;
  /// Step i's image of camera `right` (false: left), RGB, row 0 at the top.
  void image(bool right, std::uint64_t i, std::vector<std::uint8_t>& rgb) const;
  /// The run's report stored with the episode (null if none).
  nlohmann::json report() const;
  /// The whole summary as JSON (ulna episode inspect --json).
  nlohmann::json summary() const;

 private:
  h5::Handle open_dataset(const char* path) const;
  [[noreturn]] void fail(const std::string& what) const;
  // the checks of the constructor, in this order; each throws std::runtime_error without the path
  void read_rate();
  void check_shapes();
  /// check_shapes' parts: the per-step datasets' rows and columns (n joints), the two cameras',
  /// the control-rate datasets'.
  void check_step_datasets(hsize_t n);
  void check_images();
  void check_control(hsize_t n);
  std::vector<hsize_t> shape(const char* name, h5::Kind kind, std::size_t rank);
  void read_attributes();
  void read_names();
  void check_values() const;

  std::string path_;
  std::uint64_t file_bytes_ = 0;
  h5::Handle file_;
  EpisodeInfo info_;
};

}  // namespace ulna::episode

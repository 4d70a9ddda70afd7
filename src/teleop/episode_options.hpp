// ulna — what `ulna run --record-episode` asks of its episode (docs/episodes.md): plain data,
// for the run's options; the recorder that takes them is src/taps/episode_recorder.hpp.
#pragma once

#include <cstddef>
#include <string>

namespace ulna::teleop {

struct EpisodeOptions {
  std::string path;       ///< the HDF5 file (its directory must exist)
  double rate = 50.0;     ///< steps per second; the control rate must be a whole multiple [Hz]
  int image_width = 640;  ///< each camera's image [px]
  int image_height = 480;
  int image_compression = 1;      ///< deflate level of the images (0: none, 1 fast .. 9 small)
  bool images = true;             ///< the stereo pair (false: no /observations/images)
  bool block_when_full = false;   ///< wait for the writer instead of dropping (headless runs)
  double flush_period = 0.5;      ///< [s] of episode time between flushes to disk (a kill loses at most this, plus the queue)
  std::size_t queue_steps = 256;  ///< step queue [steps] (5 s at 50 Hz)
  std::size_t queue_rows = 4096;  ///< control-rate queue [cycles] (4 s at 1 kHz)
};

}  // namespace ulna::teleop

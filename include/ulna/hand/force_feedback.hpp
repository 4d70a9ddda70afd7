// ulna — force feedback (the seed's paragraphs 0019, 0021): the robot fingers' touch sensors
// drive the glove's force actuators (five channels, CyberGrasp style) and a vibration motor.
// Per finger: baseline-subtracted, low-pass filtered, thresholded, scaled, saturated and
// rate-limited. Fixed-size, allocation-free, noexcept.
#pragma once

#include <array>

namespace ulna::hand {

inline constexpr int kFingers = 5;  ///< thumb, index, middle, ring, little

struct FeedbackConfig {
  double cutoff_hz = 30.0;       ///< low-pass of the touch signal [Hz]
  double threshold = 0.05;       ///< contact below this is noise [N]
  double gain = 1.0;             ///< glove force per robot fingertip force [N/N]
  double max_force = 12.0;       ///< the actuator's limit [N]
  double rate_limit = 400.0;     ///< how fast the command may change [N/s]
  double baseline_time = 0.1;    ///< the first this long after reset estimates each sensor's zero [s]
  double vibration_scale = 2.0;  ///< touch transient giving full vibration [N]
};

/// What is sent back to the operator's glove every cycle.
struct FeedbackCommand {
  double t = 0.0;
  std::array<double, kFingers> force{};  ///< per finger [N]
  double vibration = 0.0;                ///< 0..1
};

class ForceFeedback {
 public:
  void reset() noexcept { *this = ForceFeedback(); }

  /// One update with the fingertip touch readings [N] and the palm's, dt [s] after the last.
  const FeedbackCommand& update(double t, double dt, const std::array<double, kFingers>& touch, double palm,
                                const FeedbackConfig& c) noexcept;

  const FeedbackCommand& command() const noexcept { return out_; }

 private:
  FeedbackCommand out_;
  std::array<double, kFingers> filtered_{}, baseline_{};
  double slow_ = 0.0, elapsed_ = 0.0;
  int baseline_n_ = 0;
  bool started_ = false;
};

}  // namespace ulna::hand

#include "ulna/hand/force_feedback.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace ulna::hand {

const FeedbackCommand& ForceFeedback::update(double t, double dt, const std::array<double, kFingers>& touch, double palm,
                                             const FeedbackConfig& c) noexcept {
  out_.t = t;
  if (!(dt > 0)) dt = 1e-3;
  const double a = 1.0 - std::exp(-2.0 * std::numbers::pi * c.cutoff_hz * dt);
  double total = std::isfinite(palm) ? std::max(0.0, palm) : 0.0;  // a broken pad reads as no contact, like a finger's
  for (int f = 0; f < kFingers; ++f) {
    const double x = std::isfinite(touch[f]) ? std::max(0.0, touch[f]) : 0.0;
    total += x;
    filtered_[f] = started_ ? filtered_[f] + a * (x - filtered_[f]) : x;
  }
  started_ = true;
  elapsed_ += dt;
  if (elapsed_ <= c.baseline_time) {  // the sensors' zero, from the first moments (no contact)
    ++baseline_n_;
    for (int f = 0; f < kFingers; ++f) baseline_[f] += (filtered_[f] - baseline_[f]) / baseline_n_;
  }
  for (int f = 0; f < kFingers; ++f) {
    const double contact = filtered_[f] - baseline_[f] - c.threshold;
    const double want = std::clamp(c.gain * std::max(0.0, contact), 0.0, c.max_force);
    const double step = c.rate_limit * dt;
    out_.force[f] += std::clamp(want - out_.force[f], -step, step);
  }
  // vibration: the fast part of the total contact (taps, slips), 0..1
  const double b = 1.0 - std::exp(-2.0 * std::numbers::pi * 2.0 * dt);
  slow_ += b * (std::isfinite(total) ? total - slow_ : 0.0);
  out_.vibration = std::clamp(std::abs(total - slow_) / std::max(c.vibration_scale, 1e-9), 0.0, 1.0);
  return out_;
}

}  // namespace ulna::hand

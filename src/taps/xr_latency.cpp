#include "taps/xr_latency.hpp"

namespace ulna::teleop {

namespace {

using nlohmann::json;

json latency(const LogHistogram& h) {
  return h.count() == 0 ? json(nullptr)
                        : json{{"median", h.quantile(0.5)}, {"p99", h.quantile(0.99)}, {"max", h.max()}, {"samples", h.count()}};
}

}  // namespace

void XrLatencyTap::on_sample(const SampleView& s) noexcept {
  if (s.kind != SampleView::kTracker || !s.stamped || s.side < 0 || s.side > 1) return;
  const auto side = static_cast<std::size_t>(s.side);
  if (stamped_[side]) ++superseded_;
  stamps_[side] = {s.received, s.t_sent};
  stamped_[side] = true;
}

void XrLatencyTap::on_cycle(const CycleView& v) {
  for (std::size_t i = 0; i < 2; ++i) {
    if (!stamped_[i]) continue;
    stamped_[i] = false;
    const double ms = 1e3 * (v.commanded_epoch_s - stamps_[i].t_page);
    if (!is_xr_latency_ms(ms)) {  // a page clock that is not this machine's: no latency value
      ++unmeasured_;
      continue;
    }
    last_ms_ = ms;
    input_to_command_.add(last_ms_);
    receipt_to_command_.add(std::chrono::duration<double, std::milli>(v.commanded - stamps_[i].received).count());
  }
}

void XrLatencyTap::report(RunReport& report) const {
  json& x = report.add_section("xr");
  x["input_to_command_ms"] = latency(input_to_command_);
  x["receipt_to_command_ms"] = latency(receipt_to_command_);
  x["latency_unmeasured"] = unmeasured_;
  x["samples_superseded"] = superseded_;
}

}  // namespace ulna::teleop

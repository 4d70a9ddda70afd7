#include "programs/run_summary.hpp"

#include <cmath>
#include <cstdio>
#include <limits>

#include "io/pose_json.hpp"
#include "teleop/report_compare.hpp"

namespace ulna::programs {
namespace {

using teleop::RunReport;

/// A count or 0 (a report without it).
long n(const std::optional<long>& v) { return v.value_or(0); }
/// A number, NaN without one (absent or null).
template <class T>
double num(const T& v) {
  return teleop::value_or_nan(v);
}
/// A smallest distance: +inf where no pair came within range (null in the file), NaN absent.
double distance(const std::optional<teleop::Nullable<double>>& v) {
  return !v ? std::nan("") : *v ? **v : std::numeric_limits<double>::infinity();
}

/// The summary's input lines: every kind of rejected sample, named, and the session's skipped
/// lines with the first reasons.
void print_input_summary(const RunReport& r) {
  const teleop::InputReport in = r.input.value_or(teleop::InputReport{});
  const nlohmann::json& x = r.section("xr");
  const long xr_rejected =
      x.is_object() && x.contains("rejected") && x["rejected"].is_number_integer() ? x["rejected"].get<long>() : 0;
  const std::string xr = x.is_object() ? ", headset frames " + std::to_string(xr_rejected) : "";
  std::fprintf(stderr, "  input: %ld rejected: trackers %ld (%ld jumps), gloves %ld, head %ld%s; %ld stale holds\n",
               n(in.rejected_total) + xr_rejected, n(in.rejected), n(in.jumps), n(in.glove_rejected), n(in.head_rejected),
               xr.c_str(), n(in.stale_holds));
  if (n(in.session_lines_skipped) == 0) return;
  std::fprintf(stderr, "  session: %ld of %ld lines skipped\n", n(in.session_lines_skipped), n(in.session_lines));
  for (const std::string& why : in.session_skip_reasons.value_or(std::vector<std::string>{})) {
    std::fprintf(stderr, "    %s\n", why.c_str());
  }
}

/// The summary's objects lifted and the neck's following, when the report has them.
void print_objects_and_neck(const RunReport& r) {
  if (r.objects) {
    std::string line;
    for (const auto& [name, o] : *r.objects) {
      const double lift = num(o.max_lift_m), held = num(o.held_s);
      char buf[160];
      if (held > 0.0) {
        std::snprintf(buf, sizeof buf, "%s lifted %.3f m, held %.2f s", name.c_str(), lift, held);
      } else {
        std::snprintf(buf, sizeof buf, "%s not held", name.c_str());
      }
      line += (line.empty() ? "" : "; ") + std::string(buf);
    }
    if (!line.empty()) std::fprintf(stderr, "  objects: %s\n", line.c_str());
  }
  if (r.neck) {
    const teleop::NeckReport& k = *r.neck;
    std::string joints;
    for (const std::string& j : k.joints.value_or(std::vector<std::string>{})) joints += (joints.empty() ? "" : ", ") + j;
    if (n(k.head_samples) == 0) {
      std::fprintf(stderr, "  neck (%s): no head input, held at rest\n", joints.c_str());
    } else {
      const double rms = num(k.rms_rad);
      std::fprintf(stderr, "  neck (%s): %ld head samples, %ld rejected, %ld dropouts; RMS %.4f rad while following\n",
                   joints.c_str(), n(k.head_samples), n(k.head_rejected), n(k.head_dropouts), std::isnan(rms) ? 0.0 : rms);
    }
  }
}

/// The summary's episode (its writer's section) and, in real time, the deadlines missed.
void print_episode_and_timing(const RunReport& r) {
  if (const nlohmann::json& e = r.section("episode"); e.is_object()) {
    const auto number = [&](const char* k) { return e.contains(k) && e[k].is_number() ? e[k].get<double>() : 0.0; };
    // (the episode's section, its writer's: read as numbers, printed as the counts they are)
    std::fprintf(stderr, "  episode: %s, %.0f steps at %g Hz (%.0f dropped), %.1f MB%s\n",
                 e.contains("path") && e["path"].is_string() ? e["path"].get<std::string>().c_str() : "", number("steps"),
                 number("rate_hz"), number("dropped_steps"), 1e-6 * number("bytes"),
                 e.contains("images") && e["images"].is_array() ? ", with the stereo pair" : ", no images");
  }
  if (r.deadline_misses) {
    const long misses = *r.deadline_misses, cycles = n(r.cycles);
    std::fprintf(stderr, "  real time: %ld deadline misses of %ld cycles (the loop's priority: %s)\n", misses, cycles,
                 r.loop_priority.value_or("unknown").c_str());
    if (cycles > 0 && 100 * misses > cycles) {  // more than 1 %
      std::fprintf(stderr,
                   "  WARNING: the 1 kHz loop missed %.1f %% of its deadlines: this machine was too busy for it (a\n"
                   "  browser rendering the stereo stream, a build, another run); the motion above is not what a\n"
                   "  robot would have done in real time. Close the viewer or run --headless (docs/viewer.md).\n",
                   100.0 * static_cast<double>(misses) / static_cast<double>(cycles));
    }
  }
}

}  // namespace

void print_summary(const RunReport& r) {
  const teleop::Percentiles cycle = r.cycle_us.value_or(teleop::Percentiles{});
  const teleop::TrackingReport tr = r.tracking.value_or(teleop::TrackingReport{});
  const teleop::DistanceReport d = r.min_distance.value_or(teleop::DistanceReport{});
  const teleop::AvoidanceReport av = r.avoidance.value_or(teleop::AvoidanceReport{});
  const bool contacts = r.self_contacts && *r.self_contacts;
  std::fprintf(stderr,
               "ulna run: %s, %.2f s simulated (%s, gains %s, avoidance %s)\n"
               "  cycle: median %.1f us, p99 %.1f us, max %.1f us over %ld cycles\n"
               "  tracking: joint RMS %.4f rad (outside avoidance %.4f), wrist RMS %.4f m\n"
               "  self contacts: %s; min distance arm_arm %.3f, arm_hand %.3f, hand_hand %.3f, body %.3f m\n"
               "  avoidance: %ld stops, %ld slowed cycles; safe stops %ld; NaN commands %ld\n",
               r.scenario.value_or("").c_str(), num(r.duration_s), r.mode.value_or("").c_str(), r.gains.value_or("").c_str(),
               r.avoidance_enabled.value_or(false) ? "on" : "off", num(cycle.median), num(cycle.p99), num(cycle.max), n(r.cycles),
               num(tr.joint_rms_rad), num(tr.joint_rms_free_rad), num(tr.wrist_pos_rms_m),
               contacts ? (std::to_string(**r.self_contacts) + " steps").c_str() : "unknown (this robot does not measure them)",
               distance(d.arm_arm), distance(d.arm_hand), distance(d.hand_hand), distance(d.body), n(av.stops),
               n(av.slowed_cycles), n(r.safe_stops), n(r.nan_commands));
  print_input_summary(r);
  print_objects_and_neck(r);
  print_episode_and_timing(r);
}

/// `ulna report --latency-row NAME`: one table row of a node report's latencies.
void print_latency_row(const teleop::RunReport& report, const std::string& path, const std::string& name) {
  double v[4];
  const char* keys[4][2] = {
      {"latency_us", "median"}, {"latency_us", "p99"}, {"transport_latency_us", "median"}, {"transport_latency_us", "p99"}};
  for (int i = 0; i < 4; ++i) {
    const nlohmann::json& a = report.section(keys[i][0]);
    const std::string why = a.is_null() ? "missing" : io::get_finite(a, keys[i][1], v[i]);
    if (!why.empty()) {
      throw std::runtime_error(path + ": " + keys[i][0] + "." + keys[i][1] + ": " + why +
                               " (not a report of ulna node control with samples)");
    }
  }
  std::printf("%-34s %14.0f %14.0f %14.0f %14.0f\n", name.c_str(), v[0], v[1], v[2], v[3]);
}

/// `ulna report A --compare B`: the table of checks; exit code 1 when one is outside.
int print_comparison(const teleop::RunReport& reference, const teleop::RunReport& run) {
  const auto checks = teleop::compare_reports(reference, run);
  int failed = 0;
  std::printf("%-36s %14s %14s %12s\n", "key", "reference", "run", "tolerance");
  for (const auto& c : checks) {
    std::printf("%-36s %14.6g %14.6g %12.3g  %s\n", c.key.c_str(), c.reference, c.value, c.tolerance,
                c.ok             ? "ok"
                : c.note.empty() ? "OUTSIDE"
                                 : c.note.c_str());
    failed += c.ok ? 0 : 1;
  }
  std::printf("%zu checks, %d outside the tolerances\n", checks.size(), failed);
  return failed ? 1 : 0;
}

}  // namespace ulna::programs

#include "programs/run_summary.hpp"

#include <cmath>
#include <cstdio>

#include "io/pose_json.hpp"
#include "teleop/report_compare.hpp"

namespace ulna::programs {
namespace {

/// The summary's input lines: every kind of rejected sample, named, and the session's skipped
/// lines with the first reasons.
void print_input_summary(const nlohmann::json& r) {
  const nlohmann::json& in = r["input"];
  const auto n = [&](const nlohmann::json& j, const char* k) { return j.is_object() ? j.value(k, 0L) : 0L; };
  std::string xr;
  if (r.contains("xr") && r["xr"].is_object()) xr = ", headset frames " + std::to_string(n(r["xr"], "rejected"));
  std::fprintf(stderr, "  input: %ld rejected: trackers %ld (%ld jumps), gloves %ld, head %ld%s; %ld stale holds\n",
               n(in, "rejected_total") + (xr.empty() ? 0 : n(r["xr"], "rejected")), n(in, "rejected"), n(in, "jumps"),
               n(in, "glove_rejected"), n(in, "head_rejected"), xr.c_str(), n(in, "stale_holds"));
  if (n(in, "session_lines_skipped") == 0) return;
  std::fprintf(stderr, "  session: %ld of %ld lines skipped\n", n(in, "session_lines_skipped"), n(in, "session_lines"));
  for (const auto& why : in.value("session_skip_reasons", nlohmann::json::array())) {
    if (why.is_string()) std::fprintf(stderr, "    %s\n", why.get<std::string>().c_str());
  }
}

/// The summary's objects lifted and the neck's following, when the report has them.
void print_objects_and_neck(const nlohmann::json& r) {
  auto num = [&](const nlohmann::json& j) { return j.is_number() ? j.get<double>() : std::nan(""); };
  if (r.contains("objects") && r["objects"].is_object()) {
    std::string line;
    for (const auto& [name, o] : r["objects"].items()) {
      const double lift = num(o.value("max_lift_m", nlohmann::json())), held = num(o.value("held_s", nlohmann::json()));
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
  if (r.contains("neck") && r["neck"].is_object()) {
    const auto& n = r["neck"];
    std::string joints;
    for (const auto& j : n["joints"]) joints += (joints.empty() ? "" : ", ") + j.get<std::string>();
    if (n.value("head_samples", 0L) == 0) {
      std::fprintf(stderr, "  neck (%s): no head input, held at rest\n", joints.c_str());
    } else {
      std::fprintf(stderr, "  neck (%s): %ld head samples, %ld rejected, %ld dropouts; RMS %.4f rad while following\n",
                   joints.c_str(), n.value("head_samples", 0L), n.value("head_rejected", 0L), n.value("head_dropouts", 0L),
                   n["rms_rad"].is_number() ? n["rms_rad"].get<double>() : 0.0);
    }
  }
}

/// The summary's episode and, in real time, the deadlines missed.
void print_episode_and_timing(const nlohmann::json& r) {
  if (r.contains("episode") && r["episode"].is_object()) {
    const auto& e = r["episode"];
    std::fprintf(stderr, "  episode: %s, %ld steps at %g Hz (%ld dropped), %.1f MB%s\n", e.value("path", std::string()).c_str(),
                 e.value("steps", 0L), e.value("rate_hz", 0.0), e.value("dropped_steps", 0L), 1e-6 * e.value("bytes", 0.0),
                 e["images"].is_array() ? ", with the stereo pair" : ", no images");
  }
  if (r.contains("deadline_misses")) {
    const long misses = r["deadline_misses"].get<long>(), cycles = r["cycles"].get<long>();
    std::fprintf(stderr, "  real time: %ld deadline misses of %ld cycles (the loop's priority: %s)\n", misses, cycles,
                 r.value("loop_priority", std::string("unknown")).c_str());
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

void print_summary(const nlohmann::json& r) {
  auto num = [&](const nlohmann::json& j) { return j.is_number() ? j.get<double>() : std::nan(""); };
  std::fprintf(stderr,
               "ulna run: %s, %.2f s simulated (%s, gains %s, avoidance %s)\n"
               "  cycle: median %.1f us, p99 %.1f us, max %.1f us over %ld cycles\n"
               "  tracking: joint RMS %.4f rad (outside avoidance %.4f), wrist RMS %.4f m\n"
               "  self contacts: %s; min distance arm_arm %.3f, arm_hand %.3f, hand_hand %.3f, body %.3f m\n"
               "  avoidance: %ld stops, %ld slowed cycles; safe stops %ld; NaN commands %ld\n",
               r["scenario"].get<std::string>().c_str(), num(r["duration_s"]), r["mode"].get<std::string>().c_str(),
               r["gains"].get<std::string>().c_str(), r["avoidance_enabled"].get<bool>() ? "on" : "off",
               num(r["cycle_us"]["median"]), num(r["cycle_us"]["p99"]), num(r["cycle_us"]["max"]), r["cycles"].get<long>(),
               num(r["tracking"]["joint_rms_rad"]), num(r["tracking"]["joint_rms_free_rad"]),
               num(r["tracking"]["wrist_pos_rms_m"]),
               r["self_contacts"].is_number() ? (std::to_string(r["self_contacts"].get<long>()) + " steps").c_str()
                                              : "unknown (this robot does not measure them)",
               num(r["min_distance"]["arm_arm"]), num(r["min_distance"]["arm_hand"]), num(r["min_distance"]["hand_hand"]),
               num(r["min_distance"]["body"]), r["avoidance"]["stops"].get<long>(), r["avoidance"]["slowed_cycles"].get<long>(),
               r["safe_stops"].get<long>(), r["nan_commands"].get<long>());
  print_input_summary(r);
  print_objects_and_neck(r);
  print_episode_and_timing(r);
}

/// `ulna report --latency-row NAME`: one table row of a node report's latencies.
void print_latency_row(const nlohmann::json& r, const std::string& path, const std::string& name) {
  double v[4];
  const char* keys[4][2] = {
      {"latency_us", "median"}, {"latency_us", "p99"}, {"transport_latency_us", "median"}, {"transport_latency_us", "p99"}};
  for (int i = 0; i < 4; ++i) {
    const auto a = r.find(keys[i][0]);
    const std::string why = a == r.end() ? "missing" : io::get_finite(*a, keys[i][1], v[i]);
    if (!why.empty()) {
      throw std::runtime_error(path + ": " + keys[i][0] + "." + keys[i][1] + ": " + why +
                               " (not a report of ulna node control with samples)");
    }
  }
  std::printf("%-34s %14.0f %14.0f %14.0f %14.0f\n", name.c_str(), v[0], v[1], v[2], v[3]);
}

/// `ulna report A --compare B`: the table of checks; exit code 1 when one is outside.
int print_comparison(const nlohmann::json& reference, const nlohmann::json& run) {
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

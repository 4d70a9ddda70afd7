// `ulna episode inspect|replay|video|view`: demonstration episodes (docs/episodes.md).
#include <cmath>
#include <cstdio>
#include <iostream>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "episode/episode_file.hpp"
#include "episode/video.hpp"
#include "io/terminal_text.hpp"
#include "replay/episode_replay.hpp"
#include "teleop/run_report.hpp"
#ifdef ULNA_HAVE_VIEWER
#include "replay/episode_view.hpp"
#endif

namespace ulna::cli {
namespace {

using io::terminal_safe;  // every string taken from the file printed through it
using nlohmann::json;

std::string shape_string(const std::vector<std::uint64_t>& d) {
  std::string s = "(";
  for (std::size_t i = 0; i < d.size(); ++i) s += (i ? ", " : "") + std::to_string(d[i]);
  return s + (d.size() == 1 ? ",)" : ")");
}

/// A report's number (NaN when missing or not a number: the stored report is the run's, not checked field by field).
double number(const json& j, const char* key) {
  const auto it = j.is_object() ? j.find(key) : j.end();
  return j.is_object() && it != j.end() && it->is_number() ? it->get<double>() : NAN;
}

void print_inspect(const episode::EpisodeFile& ef) {
  const episode::EpisodeInfo& I = ef.info();
  std::printf("episode %s: %s%s%s\n", terminal_safe(I.path).c_str(),
              I.complete ? "complete" : "INCOMPLETE (the run did not close it: the steps up to its last flush)",
              I.ended.empty() ? "" : "; the run ended: ", I.ended.c_str());
  std::printf("  %s %s, recorded %s by ulna %s%s\n", I.source_kind.empty() ? "source" : I.source_kind.c_str(),
              terminal_safe(I.source).c_str(), terminal_safe(I.created).c_str(), terminal_safe(I.ulna_version).c_str(),
              I.sim ? " (simulated robot)" : "");
  std::printf("  robot: %s (sha256 %s...), %zu joints, %zu touch sensors\n", terminal_safe(I.robot_model_name).c_str(),
              terminal_safe(I.robot_model_sha256.substr(0, 12)).c_str(), I.joint_names.size(), I.touch_names.size());
  std::printf("  %llu steps at %g Hz = %.2f s (t = %.3f .. %.3f s); dropped %ld steps, %ld control rows\n",
              static_cast<unsigned long long>(I.steps), I.rate_hz, I.duration_s(), I.t0, I.t1, I.dropped_steps,
              I.dropped_control_rows);
  if (I.control_rows) {
    std::printf("  %llu control cycles at %g Hz (/ulna/control: every cycle's commands and torques)\n",
                static_cast<unsigned long long>(I.control_rows), 1.0 / I.control_period_s);
  }
  if (I.images) {
    std::printf("  images: %s, %s, %llu x %llu px\n",
                I.camera_names.size() > 0 ? terminal_safe(I.camera_names[0]).c_str() : "left",
                I.camera_names.size() > 1 ? terminal_safe(I.camera_names[1]).c_str() : "right",
                static_cast<unsigned long long>(I.image_width), static_cast<unsigned long long>(I.image_height));
  } else {
    std::printf("  images: none\n");
  }
  if (const json rep = ef.report(); rep.is_object()) {
    try {  // the run report stored with the episode, read as every report is (teleop/run_report.hpp)
      const teleop::RunReport r = teleop::run_report_from_json(rep, "the episode's run report");
      const auto count = [](const std::optional<teleop::Nullable<long>>& v) { return v && *v ? double(**v) : NAN; };
      std::printf("  the run: %.0f self contacts, %.0f safe stops, joint RMS %.4f rad", count(r.self_contacts),
                  r.safe_stops ? double(*r.safe_stops) : NAN, r.tracking ? r.tracking->joint_rms_rad.value_or(NAN) : NAN);
      for (const auto& [name, ob] : r.objects.value_or(std::map<std::string, teleop::ObjectReport>{})) {
        std::printf("; %s lifted %.3f m", terminal_safe(name).c_str(), ob.max_lift_m.value_or(NAN));
      }
      std::printf("\n");
    } catch (const std::invalid_argument& e) {
      std::printf("  the run: %s\n", terminal_safe(e.what()).c_str());
    }
  }
  std::printf("  %-34s %-22s %s\n", "dataset", "shape", "dtype");
  for (const auto& d : I.datasets)
    std::printf("  %-34s %-22s %s\n", d.path.c_str(), shape_string(d.dims).c_str(), d.type.c_str());
}

void write_video(const std::string& in, const std::string& out, long every) {
  const episode::EpisodeFile ef(in);
  const episode::EpisodeInfo& I = ef.info();
  if (!I.images) throw std::runtime_error(in + ": no images (recorded with --episode-images off)");
  if (I.steps == 0) throw std::runtime_error(in + ": no steps");
  const int w = static_cast<int>(I.image_width), h = static_cast<int>(I.image_height);
  const int W = 2 * w + (2 * w) % 2, H = h + h % 2;  // side by side, even sizes
  episode::VideoWriter video(out, W, H, I.rate_hz / static_cast<double>(every));
  std::vector<std::uint8_t> left, right, frame(static_cast<std::size_t>(3) * W * H, 0);
  const std::size_t row = static_cast<std::size_t>(3) * w;
  for (std::uint64_t i = 0; i < I.steps; i += static_cast<std::uint64_t>(every)) {
    try {
      ef.image(false, i, left);
      ef.image(true, i, right);
    } catch (const std::exception&) {
      std::fprintf(stderr, "\n");  // past the progress line; the video's temporary file is removed
      throw;
    }
    for (int r = 0; r < h; ++r) {
      std::copy_n(left.data() + r * row, row, frame.data() + static_cast<std::size_t>(r) * 3 * W);
      std::copy_n(right.data() + r * row, row, frame.data() + static_cast<std::size_t>(r) * 3 * W + row);
    }
    video.add(frame.data());
    if (i % 250 == 0)
      std::fprintf(stderr, "\r  frame %llu / %llu", static_cast<unsigned long long>(i), static_cast<unsigned long long>(I.steps));
  }
  video.finish();
  std::fprintf(stderr,
               "\rulna episode video: %ld frames (%d x %d, the left and right camera side by side) at %g fps, %s, to %s\n",
               video.frames(), W, H, I.rate_hz / static_cast<double>(every), video.codec().c_str(), out.c_str());
}

/// ulna episode inspect: the summary, or one JSON object; exit code 3 for an episode cut short.
void inspect(const std::string& path, bool as_json) {
  const episode::EpisodeFile ef(path);
  if (as_json) {
    json j = ef.summary();
    const json rep = ef.report();
    for (const char* k : {"self_contacts", "safe_stops", "objects", "tracking"}) {
      if (rep.contains(k)) j["run"][k] = rep[k];
    }
    std::cout << j.dump(2) << std::endl;
  } else {
    print_inspect(ef);
  }
  if (!ef.info().complete) exit_code() = 3;  // a cut-short episode: readable, and said so
}

/// ulna episode replay: the deviations, the objects' lifts (or one JSON object).
void replay(const teleop::ReplayOptions& o, bool as_json) {
  const json r = teleop::replay_episode(o);
  // the reader refuses non-finite commands and start states; a replay that still ends in
  // non-finite joints is a failed run, not a deviation to print
  if (!std::isfinite(r["rms_qpos_deviation_rad"].get<double>()) || !std::isfinite(r["max_qpos_deviation_rad"].get<double>())) {
    throw std::runtime_error(o.path +
                             ": the replayed joints became non-finite (the simulation diverged from the "
                             "recorded commands)");
  }
  if (as_json) {
    std::cout << r.dump(2) << std::endl;
    return;
  }
  std::printf("ulna episode replay: %s, %s commands, %ld cycles, %ld steps compared\n", terminal_safe(o.path).c_str(),
              o.source.c_str(), r["cycles"].get<long>(), r["steps_compared"].get<long>());
  std::printf(
      "  largest joint deviation from the recording: %.3g rad (%s at t = %.2f s); RMS %.3g rad\n",
      r["max_qpos_deviation_rad"].get<double>(),
      r["max_qpos_deviation_joint"].is_string() ? terminal_safe(r["max_qpos_deviation_joint"].get<std::string>()).c_str() : "-",
      r["max_qpos_deviation_t"].get<double>(), r["rms_qpos_deviation_rad"].get<double>());
  if (r.contains("max_tau_deviation_nm")) {
    std::printf("  largest torque difference from the recorded torques: %.3g N m\n", r["max_tau_deviation_nm"].get<double>());
  }
  const json& recorded =
      r.contains("recorded_objects") && r["recorded_objects"].is_object() ? r["recorded_objects"] : json::object();
  const json objects = r.value("objects", json::object());
  for (const auto& [name, ob] : objects.items()) {
    const double rec = recorded.contains(name) ? number(recorded[name], "max_lift_m") : NAN;
    std::printf("  %s: lifted %.3f m, held %.2f s", terminal_safe(name).c_str(), number(ob, "max_lift_m"), number(ob, "held_s"));
    if (std::isfinite(rec)) std::printf(" (recorded: lifted %.3f m)", rec);
    std::printf("\n");
  }
  if (!r["model_matches"].get<bool>()) std::printf("  WARNING: the model is not the one recorded with\n");
}

}  // namespace

void register_episode(CLI::App& app) {
  auto* ep = app.add_subcommand("episode",
                                "demonstration episodes (HDF5, from ulna run --record-episode): inspect, replay, video, view");
  ep->require_subcommand(1);
  ep->footer(
      "The layout: docs/episodes.md.\n\nExamples:\n"
      "  ulna run --headless --scenario grasp --record-episode g.hdf5\n"
      "  ulna episode inspect g.hdf5\n  ulna episode replay g.hdf5\n  ulna episode video g.hdf5 --out g.mp4\n"
      "  ulna episode view g.hdf5");

  static std::string in_file;
  static bool in_json = false;
  auto* in = ep->add_subcommand("inspect", "what an episode holds: shapes, rate, duration, drops, the run");
  in->add_option("file", in_file, "the episode (.hdf5)")->required();
  in->add_flag("--json", in_json, "one JSON object");
  in->callback([] { inspect(in_file, in_json); });

  static teleop::ReplayOptions rp;
  static bool rp_json = false;
  auto* re = ep->add_subcommand("replay", "re-apply an episode's commands to the simulated robot from its recorded start");
  re->footer(
      "--source control (default): every control cycle's recorded commands through the controller's\n"
      "torque laws: the run again; the largest deviation of the replayed joints from the recorded\n"
      "ones is rounding (0 on the same build and machine).\n"
      "--source steps: /action alone, at the episode's rate, linearly interpolated: what a policy\n"
      "trained on the episode would command; its deviation is the cost of the step rate.");
  re->add_option("file", rp.path, "the episode (.hdf5)")->required();
  re->add_option("--model", rp.model, "the robot's description (default: the one the episode names)");
  re->add_option("--source", rp.source, "control or steps")->check(CLI::IsMember({"control", "steps"}))->capture_default_str();
  re->add_flag("--json", rp_json, "one JSON object");
  re->callback([] {
    rp.progress = !rp_json;
    replay(rp, rp_json);
  });

  static std::string vi_file, vi_out;
  static long vi_every = 1;
  auto* vi = ep->add_subcommand("video", "the episode's stereo pair side by side, as a video (FFmpeg)");
  vi->add_option("file", vi_file, "the episode (.hdf5)")->required();
  vi->add_option("--out", vi_out, "the video (.mp4 or .mkv)")->required();
  vi->add_option("--every", vi_every, "every Nth step only")->check(CLI::Range(1L, 100000L))->capture_default_str();
  vi->callback([] { write_video(vi_file, vi_out, vi_every); });

#ifdef ULNA_HAVE_VIEWER
  static teleop::EpisodeViewOptions vw;
  auto* view =
      ep->add_subcommand("view", "scrub through an episode in the viewer (a browser): the robot, the cameras, the plots");
  view->add_option("file", vw.path, "the episode (.hdf5)")->required();
  view->add_option("--serve", vw.serve, "ADDR:PORT to serve at")->capture_default_str();
  view->add_option("--model", vw.model, "the robot's description (default: the one the episode names)");
  view->add_option("--exit-after", vw.exit_after_s, "serve this long [s] and exit (tests); default: until Ctrl-C")
      ->check(CLI::PositiveNumber);
  view->callback([] { teleop::view_episode(vw); });
#endif
}

}  // namespace ulna::cli

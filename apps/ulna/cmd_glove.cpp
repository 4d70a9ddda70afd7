// `ulna glove ...`: data-glove layouts, synthetic calibration sequences, calibration, mapping.
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <random>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "io/glove_json.hpp"
#include "io/pose_json.hpp"
#include "io/terminal_text.hpp"
#include "ulna/hand/glove.hpp"

namespace ulna::cli {
namespace {

using nlohmann::json;

struct GloveCli {
  std::string layout = "cyberglove-22";
  std::string session, out, config;
  int samples = 40;
  double noise = -1.0;  // the layout's: 1 raw unit for a raw glove, 0.01 rad for one that reads angles
  unsigned seed = 1;
};

int run_synth(const GloveCli& o) {
  hand::GloveLayout g = hand::builtin_layout(o.layout);
  std::mt19937_64 rng(o.seed);
  // this glove's true calibration: a raw glove's gain and offset off by up to 25 % and 20 units; a
  // layout that reads angles (a hand tracker's) keeps its gain, its offsets off by up to 0.15 rad
  std::uniform_real_distribution<double> g_err(0.8, 1.25), o_err(-20.0, 20.0), a_err(-0.15, 0.15);
  std::normal_distribution<double> noise(0.0, o.noise >= 0 ? o.noise : g.gain_known ? 0.01 : 1.0);
  for (std::size_t i = 0; i < g.sensors.size(); ++i) {
    if (g.gain_known) {
      g.offset[i] += a_err(rng);
    } else {
      g.gain[i] *= g_err(rng);
      g.offset[i] += o_err(rng);
    }
  }
  std::ofstream f(o.out);
  if (!f) throw std::runtime_error("cannot write " + o.out);
  double t = 0.0;
  for (const auto& [pose, angles] : g.poses) {
    for (int k = 0; k < o.samples; ++k, t += 0.01) {
      std::vector<double> a = angles;
      for (double& v : a) v = std::isnan(v) ? 0.1 * std::sin(7.0 * t) : v;  // free sensors wander
      auto raw = hand::raw_for_sensor_angles(g, a);
      for (double& r : raw) r += noise(rng);
      f << json{{"t", t}, {"side", "right"}, {"pose", pose}, {"glove_raw", raw}}.dump() << '\n';
    }
  }
  std::ofstream truth(o.out + ".truth.json");
  truth << json{{"layout", o.layout}, {"gain", g.gain}, {"offset", g.offset}}.dump(2) << '\n';
  std::fprintf(stderr, "ulna glove synth: %zu poses x %d samples of a %s glove to %s (true calibration in %s.truth.json)\n",
               g.poses.size(), o.samples, o.layout.c_str(), o.out.c_str(), o.out.c_str());
  return 0;
}

int run_calibrate(const GloveCli& o) {
  const hand::GloveLayout g = hand::builtin_layout(o.layout);
  std::ifstream f(o.session);
  if (!f) throw std::runtime_error("cannot open " + o.session);
  std::vector<hand::CalibrationSample> samples;
  io::JsonLinesReader lines(f);
  json j;
  std::string why;
  long skipped = 0, read = 0;
  std::string reasons;  // the first three
  while (lines.next(j, why)) {
    hand::CalibrationSample s;
    if (!j.is_discarded()) why = io::get_string(j, "pose", s.pose);
    if (why.empty()) why = io::parse_glove_raw(j, g.sensors.size(), s.raw);
    if (why.empty() && std::none_of(g.poses.begin(), g.poses.end(), [&](const auto& p) { return p.first == s.pose; })) {
      why = "unknown pose \"" + s.pose + "\" for the " + g.name;
    }
    ++read;
    if (!why.empty()) {
      std::fprintf(stderr, "ulna glove calibrate: %s:%ld: %s (skipped)\n", o.session.c_str(), lines.line(),
                   io::terminal_safe(why).c_str());
      if (++skipped <= 3) reasons += "\n  line " + std::to_string(lines.line()) + ": " + why.substr(0, 300);
      continue;
    }
    samples.push_back(std::move(s));
  }
  if (samples.empty()) {  // nothing to fit: an error, never a default calibration
    throw std::runtime_error(o.session + ": no usable calibration samples: " + std::to_string(read) + " lines read, " +
                             std::to_string(skipped) + " skipped" + (read == 0 ? " (the session is empty)" : "") + reasons);
  }
  const hand::CalibrationResult r = hand::calibrate(g, samples);
  hand::GloveLayout calibrated = g;
  calibrated.gain = r.gain;
  calibrated.offset = r.offset;
  json out{{"layout", o.layout}, {"gain", r.gain}, {"offset", r.offset}};
  json residual = json::object();
  for (std::size_t i = 0; i < g.sensors.size(); ++i) {
    residual[g.sensors[i]] = std::isnan(r.residual[i]) ? json(nullptr) : json(r.residual[i]);
  }
  out["calibration"] = {{"ok", r.ok}, {"samples", samples.size()}, {"residual_rad", residual}, {"problems", r.problems}};
  std::ofstream w(o.out);
  if (!w) throw std::runtime_error("cannot write " + o.out);
  w << out.dump(2) << '\n';
  double worst = 0;
  for (double e : r.residual) worst = std::isnan(e) ? worst : std::max(worst, e);
  std::fprintf(stderr, "ulna glove calibrate: %zu samples (%ld lines skipped), %zu sensors; worst residual %.2f deg; %s\n",
               samples.size(), skipped, g.sensors.size(), worst * 180.0 / M_PI, r.ok ? "calibration OK" : "NOT good enough:");
  for (const auto& p : r.problems) std::fprintf(stderr, "  %s\n", p.c_str());
  std::fprintf(stderr, "  written to %s\n", o.out.c_str());
  return r.ok ? 0 : 1;
}

int run_map(const GloveCli& o) {
  const io::GloveConfig c = io::read_glove_config(o.config);
  const hand::GloveMapper mapper(c.layout, c.robot);
  std::vector<double> human(hand::kHumanJoints);
  long failed = 0;
  io::JsonLinesReader lines(std::cin);
  json j;
  std::string why;
  while (lines.next(j, why)) {
    std::vector<double> raw;
    double t = 0.0;
    if (!j.is_discarded()) why = io::parse_glove_raw(j, c.layout.sensors.size(), raw);
    if (why.empty()) why = io::get_finite(j, "t", t, /*required=*/false);
    if (!why.empty()) {
      std::cout << json{{"line", lines.line()}, {"status", "error"}, {"error", why}} << '\n';
      ++failed;
      continue;
    }
    mapper.human_angles(raw, human);
    const GloveSample s = mapper.map(t, raw);
    json out{{"wrist_pitch", s.wrist_pitch}, {"wrist_yaw", s.wrist_yaw}, {"hand", s.hand}, {"human", human}};
    if (j.contains("t")) out["t"] = t;
    std::cout << out << '\n';
  }
  return failed ? 1 : 0;
}

}  // namespace

void register_glove(CLI::App& app) {
  static GloveCli o;
  auto* glove = app.add_subcommand("glove", "data gloves: layouts, calibration, mapping to the robot hand");
  glove->require_subcommand(1);
  auto* layouts = glove->add_subcommand("layouts", "print the built-in glove layouts as JSON");
  layouts->callback([] {
    for (const auto& n : hand::builtin_layout_names()) std::cout << io::to_json(hand::builtin_layout(n)).dump() << '\n';
  });
  auto* synth = glove->add_subcommand("synth", "write a synthetic calibration sequence of a glove with unknown calibration");
  synth->footer("Example:\n  ulna glove synth --layout cyberglove-22 --out calib.jsonl --noise 1.0");
  synth->add_option("--layout", o.layout, "glove layout")->check(glove_layout_name())->capture_default_str();
  synth->add_option("--out", o.out, "session file")->required();
  synth->add_option("--samples", o.samples, "samples per pose (1 to 100000)")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  synth
      ->add_option("--noise", o.noise,
                   "raw sensor noise (standard deviation, raw units; default 1, or 0.01 for a layout "
                   "that reads angles [rad])")
      ->check(kNonNegative);
  synth->add_option("--seed", o.seed, "seed")->capture_default_str();
  synth->callback([] { exit_code() = run_synth(o); });
  auto* cal = glove->add_subcommand("calibrate", "fit gain and offset per sensor from a recorded sequence");
  cal->footer(
      "Reads JSON Lines {\"pose\": \"fist\", \"glove_raw\": [...]} recorded while the operator holds\n"
      "the layout's poses: flat, fist, spread, opposition, wrist_flexion, wrist_extension,\n"
      "wrist_radial, wrist_ulnar. Writes a glove configuration with the fitted gains, offsets and\n"
      "residuals; exits 1 with the reasons when the sequence is not good enough.\n\n"
      "Example:\n  ulna glove calibrate --session calib.jsonl --out glove.json");
  cal->add_option("--layout", o.layout, "glove layout")->check(glove_layout_name())->capture_default_str();
  cal->add_option("--session", o.session, "calibration sequence")->required()->check(CLI::ExistingFile);
  cal->add_option("--out", o.out, "glove configuration to write")->required();
  cal->callback([] { exit_code() = run_calibrate(o); });
  auto* map = glove->add_subcommand("map", "raw glove values to human joint angles and robot hand targets");
  map->footer("Reads {\"glove_raw\": [...]} lines on stdin.\n\nExample:\n  ulna glove map --config glove.json < raw.jsonl");
  map->add_option("--config", o.config, "glove configuration (from `ulna glove calibrate`)")
      ->required()
      ->check(CLI::ExistingFile);
  map->callback([] { exit_code() = run_map(o); });
}

}  // namespace ulna::cli

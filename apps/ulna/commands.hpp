// Sub-command registration for the `ulna` CLI: each command parses its arguments and wires
// library pieces together (src/, bench/cli/); the logic is in the library.
#pragma once

#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "programs/chain_tools.hpp"
#include "ulna/hand/glove.hpp"
#include "ulna/scenarios.hpp"

namespace ulna::cli {

void register_kinematics(CLI::App& app);     // ik, fk
void register_bench_program(CLI::App& app);  // bench: runs ulna-bench (cmd_bench_program.cpp)
void register_bench(CLI::App& bench);        // ulna-bench's ik, sim, geometry, cycle (cmd_bench.cpp)
void register_glove(CLI::App& app);          // glove layouts|synth|calibrate|map
void register_sim(CLI::App& app);            // sim, snapshot (needs MuJoCo)
void register_geometry(CLI::App& app);       // mass, check, geometry pairs (needs MuJoCo)
void register_run(CLI::App& app);            // run, record (needs MuJoCo)
void register_operator(CLI::App& app);       // calibrate, retarget, import-bvh (needs MuJoCo)
void register_node(CLI::App& app);           // node keygen|robot (needs Fast DDS and MuJoCo)
void register_episode(CLI::App& app);        // episode inspect|replay|video|view (needs MuJoCo)
void register_chain(CLI::App& app);          // arm (needs MuJoCo)
void register_unitree(CLI::App& app);        // unitree check (needs Fast DDS)

/// Any robot's arm chain for `ulna ik|fk --model` (src/programs/chain_tools.hpp, needs MuJoCo).
using ChainCliOptions = programs::ChainOptions;
/// `ulna ik|fk --model` (cmd_chain.cpp): a chain that is not one of the model's a usage error.
int run_chain(const ChainCliOptions& o, bool summary, bool ik);

/// "WIDTHxHEIGHT" (16 to 4096 px a side) for --episode-image; throws CLI::ValidationError.
inline void parse_image_size(const std::string& s, int& width, int& height) {
  int w = 0, h = 0;
  char x = 0, extra = 0;
  if (std::sscanf(s.c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 || (x != 'x' && x != 'X') || w < 16 || h < 16 || w > 4096 ||
      h > 4096) {
    throw CLI::ValidationError("--episode-image", "expected WIDTHxHEIGHT, 16 to 4096 px a side (e.g. 640x480), got '" + s + "'");
  }
  width = w;
  height = h;
}

/// An option's value that names one of a set (a scenario, a glove layout, a pose): a usage
/// error naming the option and the accepted values otherwise (docs/hardening.md).
inline CLI::Validator one_of(const std::vector<std::string>& names) {
  std::string list;
  for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
  return CLI::Validator(
      [names, list](std::string& s) -> std::string {
        for (const auto& n : names) {
          if (s == n) return {};
        }
        return "'" + s + "' is not one of: " + list;
      },
      "{" + list + "}");
}
inline CLI::Validator scenario_name() { return one_of(scenario_names()); }
inline CLI::Validator glove_layout_name() { return one_of(hand::builtin_layout_names()); }
inline CLI::Validator pose_name() { return one_of({"zero", "ready"}); }

/// --episode-rate against the control period [s]: the control rate divided by a whole number
/// (docs/episodes.md), else a usage error listing the nearest rates that are.
inline void check_episode_rate(double rate, double control_period) {
  const double control_hz = 1.0 / control_period;
  const double per = control_hz / rate;
  const double n = std::round(per);
  if (std::isfinite(per) && n >= 1 && std::abs(per - n) <= 1e-9 * per) return;
  std::string near;
  const double lo = std::max(1.0, std::floor(per)), hi = std::max(1.0, std::ceil(per));
  for (double k : {lo, hi == lo ? lo + 1 : hi}) {
    char b[32];
    std::snprintf(b, sizeof b, "%.6g", control_hz / k);
    near += (near.empty() ? "" : " or ") + std::string(b);
  }
  char b[200];
  std::snprintf(b, sizeof b,
                "%.6g Hz is not the control rate (%.6g Hz) divided by a whole number (%.6g / 1, 2, 3, ...; the nearest: %s Hz)",
                rate, control_hz, control_hz, near.c_str());
  throw CLI::ValidationError("--episode-rate", b);
}

/// Exit code a command asks main() to return (set by the command's callback).
int& exit_code();

/// Number validators that, unlike CLI11's PositiveNumber and NonNegativeNumber, refuse
/// nan and inf (a NaN compares false with everything, so `x <= 0` lets it through), and
/// numbers past `upper`.
inline CLI::Validator finite_number(double lower, bool lower_open, double upper = 1e12) {
  return CLI::Validator(
      [lower, lower_open, upper](std::string& s) -> std::string {
        double v = 0.0;
        if (!CLI::detail::lexical_cast(s, v) || !std::isfinite(v)) return "not a finite number: " + s;
        if (lower_open ? !(v > lower) : !(v >= lower))
          return (lower_open ? "must be > " : "must be >= ") + std::to_string(lower) + ": " + s;
        if (v > upper) return "must be at most " + std::to_string(upper) + ": " + s;
        return {};
      },
      lower_open ? "POSITIVE" : "NONNEGATIVE");
}
inline const CLI::Validator kPositive = finite_number(0.0, true);
inline const CLI::Validator kNonNegative = finite_number(0.0, false);
/// A duration [s]: positive, at most one day (a session's longest, docs/hardening.md).
inline const CLI::Validator kDuration = finite_number(0.0, true, 86400.0);

}  // namespace ulna::cli

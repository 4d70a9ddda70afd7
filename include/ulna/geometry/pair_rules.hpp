// ulna — how interference avoidance treats each pair of the robot's geoms, decided once from
// the model (docs/geometry.md, "Pair decisions"):
//   scaled    the seed's pairs (arm-arm, an arm vs the other hand, hand-hand): they scale their
//             sides' motion down within the slow-down band, as the seed's avoidance does;
//   guarded   the robot against itself (an arm or hand vs the torso or head, a hand vs its own
//             arm): the commanded step may not bring the pair closer than its limit, and it
//             retreats along the distance gradient when inside; motion that keeps it at least
//             that far apart is never slowed, however close it sits by construction;
//   excluded  a pair that cannot touch over the joints between its bodies (sampled over their
//             ranges, the rest of the robot at rest), or one already touching at rest:
//             measured and reported, never acted on.
#pragma once

#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "ulna/geometry/geometry_sim.hpp"

namespace ulna::geometry {

enum class PairRule : std::uint8_t { kScaled, kGuarded, kExcluded };
std::string_view to_string(PairRule r) noexcept;

/// Why a pair has its rule.
enum class PairReason : std::uint8_t {
  kSeedPair,        ///< scaled: arm-arm, an arm vs the other hand, hand-hand
  kCanTouch,        ///< guarded: the robot against its own body or its own arm
  kCannotTouch,     ///< excluded: apart over every sampled configuration of the joints between
  kTouchingAtRest,  ///< excluded: within touch_distance at rest
  kNeckGroup,       ///< scaled: a head its neck moves vs an arm or hand (set by control::Avoidance)
};
std::string_view to_string(PairReason r) noexcept;

struct PairDecision {
  PairRule rule = PairRule::kScaled;
  PairReason reason = PairReason::kSeedPair;
  double rest_distance = 0.0;  ///< at the rest configuration [m]
  /// The smallest distance found over the joints between the pair's bodies (one the other's
  /// ancestor; sampled and refined) [m]; +inf where the bodies are on different branches.
  double min_over_joints = 0.0;
  int joints_between = 0;  ///< how many joints that minimum is taken over
  double limit = 0.0;      ///< guarded: the distance the command keeps [m]
};

struct PairRuleOptions {
  double d_stop = 0.01;          ///< a guarded pair's limit: min(d_stop, rest / 2) [m]
  double touch_distance = 1e-3;  ///< closer than this counts as touching [m]
  int samples = 4096;            ///< configurations of the joints between, per pair
};

/// Whether a pair is one of the seed's (arm-arm, an arm vs the other hand, hand-hand).
bool is_seed_pair(const GeometryModel& model, const GeometryModel::Pair& pair) noexcept;

/// Each pair's decision (model.pairs order). `rest`, `lower`, `upper`: per configuration entry
/// (model.nq): the rest configuration and the joints' ranges (clamped to one turn).
std::vector<PairDecision> decide_pairs(const GeometryModel& model, std::span<const double> rest, std::span<const double> lower,
                                       std::span<const double> upper, const PairRuleOptions& options = {});

}  // namespace ulna::geometry

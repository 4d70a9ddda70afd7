// ulna — any robot's arm: the chain of hinge joints from the torso to the forearm, read from
// the robot's description, and the elbow-first inverse on it (docs/arm_chains.md).
//
// Frames: W is the frame the chain was read in (the model's world, every joint outside the
// chain at its reference). The zero configuration is every chain joint at q0 (MuJoCo's qpos0);
// there, joint i's axis is the line (point_i, axis_i) in W, and the chain is the product of
// exponentials
//   X_WT(q) = exp(xi_1 (q_1 - q0_1)) ... exp(xi_n (q_n - q0_n)) X_WT0,
// the tracker frame T being the forearm body's frame (or its `{side}_tracker` site).
//
// The elbow point E lies on the elbow's axis (where it comes closest to the last shoulder
// axis): it is fixed in the forearm, so the tracker pose gives it first (p_WE = X_WT p_TE);
// the shoulder joints place it; the joints after the elbow orient the forearm.
//
// The types are plain data: a const ChainModel built once (the classified chain and what its
// solve precomputes) and a ChainData each solve writes, as Pinocchio's Model and Data. Building
// and classifying a chain allocates; forward kinematics and solve_chain do not (fixed-size,
// noexcept). The implementation is in
// src/kinematics/, a file per part (docs/arm_chains.md, "Where the code is").
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "ulna/arm_kinematics.hpp"

namespace ulna {

/// Most joints a chain (torso to the tracker body) may have.
inline constexpr int kMaxChainJoints = 8;

/// Chain joint values [rad], the first ArmChain::joints.size() used (8).
using ChainAngles = std::array<double, kMaxChainJoints>;

/// One hinge joint of a chain, at the zero configuration.
struct ChainJoint {
  std::string name;
  int id = -1;                                                   ///< its index in the description it was read from (-1: none)
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();               ///< unit axis in W
  Eigen::Vector3d point = Eigen::Vector3d::Zero();               ///< a point on the axis, in W [m]
  double q0 = 0.0;                                               ///< its value at the zero configuration [rad]
  double lower = -3.141592653589793, upper = 3.141592653589793;  ///< limits [rad]
};

/// How the inverse is solved (ArmChain::classify decides; docs/arm_chains.md).
enum class ChainClass : std::uint8_t {
  kSeed,  ///< three shoulder axes through one point, the elbow on the upper-arm axis, a forearm roll through the elbow: closed form
  kNearSeed,  ///< the seed's five roles, axes that miss: the nearest ideal arm's closed form, then Levenberg-Marquardt
  kNoRoll,    ///< three shoulder joints and an elbow: the elbow exact, then the forearm direction, the roll left free
  kGeneral,   ///< any other joint count: Levenberg-Marquardt from the previous solution and the zero configuration
};

std::string_view to_string(ChainClass c) noexcept;

/// One arm of a robot, as its description gives it.
struct ArmChain {
  Side side = Side::kRight;
  std::vector<ChainJoint> joints;  ///< the torso to the tracker body, in order (<= kMaxChainJoints)
  std::vector<ChainJoint> wrist;   ///< the joints after the tracker body (not the IK's)
  int elbow = -1;                  ///< index of the elbow in joints
  int roll = -1;                   ///< index of the forearm roll, or -1
  std::string tracker_body;        ///< the body (and site, if any) of the tracker frame
  std::string tracker_site;
  int tracker_body_id = -1, tracker_site_id = -1;  ///< their indices in the description (-1: none)
  Pose X_WT0;                                      ///< the tracker frame at the zero configuration

  // Derived by classify():
  ChainClass cls = ChainClass::kGeneral;
  Eigen::Vector3d p_TE = Eigen::Vector3d::Zero();   ///< the elbow point in T [m]
  Eigen::Vector3d f_T = Eigen::Vector3d::UnitX();   ///< the forearm direction (elbow to wrist) in T, unit
  Eigen::Vector3d p_WC0 = Eigen::Vector3d::Zero();  ///< the shoulder centre (closest to the shoulder axes) [m]
  double shoulder_miss = 0.0;                       ///< the largest distance from the shoulder centre to a shoulder axis [m]
  double elbow_offset = 0.0;                        ///< distance of the elbow point from the last shoulder axis [m]
  double roll_offset = 0.0;                         ///< distance of the elbow point from the roll axis [m]
  double upper_arm = 0.0;                           ///< shoulder centre to elbow point [m]
  double forearm = 0.0;                             ///< elbow point to where the forearm ends (the wrist point) [m]
  /// For the forward kinematics, derived by classify() (modified Denavit-Hartenberg): joint 0's
  /// frame in W (z along its axis); joint i's frame turns q_i - q0_i + dh_phi[i] about its z,
  /// moves dh_a[i] along its x (the common normal to joint i+1's axis), turns about x by the
  /// angle with cosine and sine dh_cos_alpha[i], dh_sin_alpha[i] and moves dh_d[i] along the new z
  /// to joint i+1's frame; the last joint's frame holds T at X_last. (8 each)
  Pose X_W0, X_last;
  std::array<double, kMaxChainJoints> dh_phi{}, dh_a{}, dh_cos_alpha{}, dh_sin_alpha{}, dh_d{};
  /// Where joint i's and i+1's axes are nearly parallel (but not quite: their common normal's
  /// feet are ill-conditioned), joint i+1's frame in joint i's as a whole transform instead (8).
  std::array<bool, kMaxChainJoints> dh_general{};
  std::array<Pose, kMaxChainJoints> dh_L{};
  bool dh_any_general = false;  ///< any dh_general (else the kinematics' loop has no such test)

  int size() const noexcept { return static_cast<int>(joints.size()); }

  /// Derives the elbow point, the forearm direction, the shoulder centre and the class from
  /// joints, elbow, roll and X_WT0. `wrist_point` (in W, zero configuration) is where the
  /// forearm ends, for the direction when there is no roll. Throws std::invalid_argument
  /// naming what is wrong (no elbow, too many joints, an axis of zero length).
  void classify(const Eigen::Vector3d& wrist_point, double meet_tolerance = 1e-9);
};

/// The zero configuration (every q0).
ChainAngles zero_configuration(const ArmChain& c) noexcept;

/// Forward kinematics by the product of exponentials: the tracker pose and the elbow point in W.
struct ChainPose {
  Pose X_WT;
  Eigen::Vector3d p_WE = Eigen::Vector3d::Zero();
};
ChainPose chain_fk(const ArmChain& c, const ChainAngles& q) noexcept;

/// The outcome of one chain solve.
struct ChainIkResult {
  ChainAngles q{};                  ///< the chain's joints [rad]
  IkStatus status = IkStatus::kOk;  ///< ok, clamped, inconsistent (not reachable), not_converged, invalid (nothing solved)
  Eigen::Vector3d p_WE = Eigen::Vector3d::Zero();  ///< the elbow point reached [m]
  double residual_elbow = 0.0;                     ///< |elbow reached - elbow asked| [m]
  double residual_direction = 0.0;                 ///< angle between the forearm directions [rad]
  double residual_roll = 0.0;                      ///< the roll about the forearm left [rad] (free without a roll joint)
  int iterations = 0;                              ///< Levenberg-Marquardt iterations, over every start tried
  int starts = 0;                                  ///< starts tried
  std::uint32_t clamped_mask = 0;                  ///< bit i: joint i at a limit
};

/// Options of the chain solver.
struct ChainIkOptions {
  int max_iterations = 30;  ///< per start
  /// Levenberg-Marquardt stops below these (the elbow [m]; the forearm's direction and roll
  /// [rad]): ten times inside reach_tolerance, where one more step (quadratic convergence)
  /// would cost a fifth of a solve and buy digits no arm has.
  double tolerance_m = 1e-10;
  double tolerance_rad = 1e-10;
  double reach_tolerance = 1e-9;  ///< above this residual the pose is not reachable (inconsistent)
};

/// A chain's solve model, as Pinocchio's Model: everything a solve reads and never writes,
/// built once from a classified chain and shared, const, by every solver of it (ChainIkSolver
/// holds it by a shared pointer: a copied solver costs its ChainData). Building allocates and
/// throws std::invalid_argument for a chain that is not classified.
struct ChainModel {
  ArmChain chain;          ///< classified (ArmChain::classify)
  ChainIkOptions options;  ///< the solver's
  /// For arms near the seed's class: the nearest ideal arm and four arms between it and this
  /// one, along which a solution is continued when no direct start converges (5 or none).
  std::vector<ArmChain> homotopy;
  /// For chains with more than three joints before the elbow (a clavicle): the last three,
  /// the elbow and the roll as a chain of their own, solved in closed form for the joints
  /// before them held (at the previous solution's values, at the zero configuration) (1 or none).
  std::vector<ArmChain> tail;

  explicit ChainModel(const ArmChain& chain, const ChainIkOptions& options = {});
};

/// What a solve writes, as Pinocchio's Data: the previous solution (the next solve's warm
/// start and its branch preference) and the chain's pose there. Plain data, fixed size.
struct ChainData {
  ChainAngles previous{};
  ChainPose previous_pose{};  ///< the chain's pose at previous, when valid (a cold solve skips the tracking start without it)
  bool previous_pose_valid = false;

  explicit ChainData(const ChainModel& model) noexcept : previous(zero_configuration(model.chain)) {}
  /// The next solve starts from `q` (its pose computed then).
  void reset(const ChainAngles& q) noexcept {
    previous = q;
    previous_pose_valid = false;
  }
  /// A solve's answer becomes the previous solution, with the pose it reached.
  void set_previous(const ChainAngles& q, const Pose& X_WT, const Eigen::Vector3d& p_WE) noexcept {
    previous = q;
    previous_pose = {X_WT, p_WE};
    previous_pose_valid = true;
  }
};

/// The elbow-first inverse of a chain (docs/arm_chains.md): the elbow point from the tracker
/// pose; then, with priority in this order, the elbow placed, the forearm's direction, its
/// roll. Seed-class chains are solved in closed form; near-class chains by Levenberg-Marquardt
/// steps (damped Gauss-Newton on the weighted errors) from the nearest ideal arm's closed form
/// and from the previous solution; chains with fewer joints than the pose constrains leave the
/// roll free. Joint limits are kept: a solution outside them is tried from the other branches,
/// else the joints are held at the limits and the rest re-solved (status clamped). Where no
/// start converges (near the shoulder's singularity, where the ideal arm's branches and the
/// real arm's part), each branch of the ideal arm is continued to the real arm through four
/// arms between them. The start strategies are tried in order, a file each
/// (src/kinematics/starts/); on success the result becomes data's previous solution.
/// `data` is `model`'s (ChainData(model)). noexcept, no allocation.
ChainIkResult solve_chain(const ChainModel& model, ChainData& data, const Pose& X_WT) noexcept;

/// As solve_chain(), the elbow anywhere on the ray from p_WC along u (unit, in W) instead of at
/// a point: the forearm's direction and roll from X_WT exactly, the elbow's distance the
/// chain's own. Levenberg-Marquardt from the previous solution only (drive_chain). noexcept, no
/// allocation.
ChainIkResult solve_chain_along(const ChainModel& model, ChainData& data, const Pose& X_WT, const Eigen::Vector3d& p_WC,
                                const Eigen::Vector3d& u) noexcept;

/// A chain's solver: its shared const ChainModel and its own ChainData.
class ChainIkSolver {
 public:
  explicit ChainIkSolver(const ArmChain& chain, const ChainIkOptions& options = {})
      : model_(std::make_shared<const ChainModel>(chain, options)), data_(*model_) {}
  /// A copy shares the model and copies the data. There is no move, so a solver that was
  /// "moved from" still holds its model.
  ChainIkSolver(const ChainIkSolver&) = default;
  ChainIkSolver& operator=(const ChainIkSolver&) = default;

  /// Solves for the tracker pose X_WT (solve_chain).
  ChainIkResult solve(const Pose& X_WT) noexcept { return solve_chain(*model_, data_, X_WT); }
  /// The elbow on a ray (solve_chain_along).
  ChainIkResult solve_along(const Pose& X_WT, const Eigen::Vector3d& p_WC, const Eigen::Vector3d& u) noexcept {
    return solve_chain_along(*model_, data_, X_WT, p_WC, u);
  }

  void reset(const ChainAngles& q) noexcept { data_.reset(q); }
  const ChainAngles& previous() const noexcept { return data_.previous; }
  const ArmChain& chain() const noexcept { return model_->chain; }
  const ChainModel& model() const noexcept { return *model_; }
  const ChainData& data() const noexcept { return data_; }

 private:
  std::shared_ptr<const ChainModel> model_;
  ChainData data_;
};

// ---------------------------------------------------------------------------------------
// Driving a chain with the seed's arm targets (docs/arm_chains.md, "The whole loop")
// ---------------------------------------------------------------------------------------

/// How the controller's targets for the seed's ideal arm (include/ulna/arm_kinematics.hpp: the
/// tracker pose X_ST in a shoulder frame S, for lengths e1, e2) become a chain's tracker pose.
/// S has its origin at the chain's shoulder centre and the robot base's axes; e1 and e2 are the
/// chain's upper-arm and forearm lengths; the chain's tracker frame T sits in the ideal arm's
/// tracker frame Ts by the fixed rotation R_TsT, chosen so that the chain's zero configuration
/// is the ideal arm's with the forearm roll q5 = 0 (and q3 = 0 where the elbow is straight).
/// The elbow then lands where the ideal arm's is, relative to the shoulder centre, and the
/// forearm points the same way with the same roll.
struct SeedMap {
  ArmParams params;                                     ///< e1, e2, the side; the seed's branch limits
  Pose X_WS;                                            ///< the shoulder frame S in W
  Eigen::Matrix3d R_TsT = Eigen::Matrix3d::Identity();  ///< the chain's tracker frame in the ideal arm's
  std::array<int, kTrackedDof> slot{};                  ///< the chain joint of the ideal arm's q1..q5 (-1: none)
};

/// The map for a chain whose joints take the seed's roles: three joints before the elbow and
/// at most a forearm roll after it (H1's 4 joints, G1's 5). R_WB: the robot base's axes in W.
/// Throws std::invalid_argument naming the chain's shape otherwise.
SeedMap seed_map(const ArmChain& c, const Eigen::Matrix3d& R_WB);

/// The chain's tracker pose X_WT that puts its elbow and forearm where the ideal arm's X_ST
/// puts them (the IK target). With `elbow_distance` > 0 the elbow goes that far from the
/// shoulder centre along the ideal arm's upper arm instead of e1: a real arm's elbow (offsets,
/// tilted axes) reaches a shell of distances, not a sphere, and its own distance keeps the
/// target inside it (drive_chain). noexcept, no allocation.
Pose chain_tracker_target(const ArmChain& c, const SeedMap& m, const Pose& X_ST, double elbow_distance = 0.0) noexcept;

/// The chain's joints for the ideal arm's target X_ST, as the controller drives a real arm:
/// the elbow on the ideal arm's upper-arm ray from the shoulder centre (a real arm's elbow
/// reaches a shell of distances, and where it sits in it is the arm's own: with offsets the
/// shoulder yaw moves it), the forearm's direction and roll as the ideal arm's,
/// Levenberg-Marquardt from the previous solution (solve_along). Where that does not
/// converge: the elbow at the previous solution's distance along the ray, solved as solve()
/// does, re-solved once at the distance reached when it differs by more than 1e-6 m.
/// noexcept, no allocation.
ChainIkResult drive_chain(ChainIkSolver& ik, const SeedMap& m, const Pose& X_ST) noexcept;

/// Where the chain's forearm ends (its elbow point plus the forearm length along the forearm)
/// at q, in S [m]: the ideal arm's tracker origin. noexcept, no allocation.
Eigen::Vector3d seed_wrist(const ArmChain& c, const SeedMap& m, const ChainAngles& q) noexcept;

}  // namespace ulna

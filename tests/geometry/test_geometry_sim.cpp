// The geometric simulator against MuJoCo's own computations, KDL and brute-force FCL.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <random>

#include "peers/fcl_pairs.hpp"
#include "peers/kdl_arm.hpp"
#include "ulna/geometry/geometry_sim.hpp"
#include "sim/geometry_from_mujoco.hpp"
#include "sim/mujoco_model.hpp"

namespace ulna::geometry {
namespace {

using Vec6 = Eigen::Matrix<double, 6, 1>;
const std::string kScene = std::string(ULNA_MODEL_DIR) + "/scene.xml";

class GeometrySimTest : public ::testing::Test {
 protected:
  void SetUp() override {
    mj = sim::load_model(kScene);
    d.reset(mj_makeData(mj.get()));
    model = sim::geometry_model_from_mujoco(mj.get());
    data = make_data(model);
  }

  /// Random robot joint angles within the limits; objects at rest where the model puts them.
  std::vector<double> random_configuration(std::mt19937_64& rng) const {
    std::vector<double> q = sim::default_configuration(mj.get());
    for (const auto& j : model.joints) {
      const int id = mj_name2id(mj.get(), mjOBJ_JOINT, j.name.c_str());
      std::uniform_real_distribution<double> u(mj->jnt_range[2 * id], mj->jnt_range[2 * id + 1]);
      q[j.qpos] = u(rng);
    }
    return q;
  }

  std::vector<double> named(std::initializer_list<std::pair<const char*, double>> both_arms) const {
    std::vector<double> q = sim::default_configuration(mj.get());
    for (const auto& [suffix, v] : both_arms) {
      for (const char* side : {"right_", "left_"}) q[model.config_index(std::string(side) + suffix)] = v;
    }
    return q;
  }

  void mujoco_at(const std::vector<double>& q) {
    mj_resetData(mj.get(), d.get());
    std::copy(q.begin(), q.end(), d->qpos);
    mj_forward(mj.get(), d.get());
  }

  int dof(Side side, int k) const {
    const auto& j = model.joints[model.arms[side == Side::kRight ? 0 : 1].joints[k]];
    return mj->jnt_dofadr[mj_name2id(mj.get(), mjOBJ_JOINT, j.name.c_str())];
  }

  sim::ModelPtr mj;
  sim::DataPtr d;
  GeometryModel model;
  GeometryData data;
};

TEST_F(GeometrySimTest, TheModelComesFromTheMjcf) {
  EXPECT_EQ(model.bodies.front().name, "torso");
  EXPECT_EQ(model.joints.size(), 54u);
  EXPECT_EQ(model.nq, mj->nq);
  int counts[kCategories] = {};
  for (const auto& p : model.pairs) ++counts[static_cast<int>(p.category)];
  for (int c = 0; c < kCategories; ++c) EXPECT_GT(counts[c], 0) << to_string(static_cast<Category>(c));
  EXPECT_TRUE(model.excluded_always_touching.empty());
  RecordProperty("pairs", static_cast<int>(model.pairs.size()));
}

TEST_F(GeometrySimTest, PosesEqualMujoco) {
  std::mt19937_64 rng(1);
  for (int n = 0; n < 500; ++n) {
    const auto q = random_configuration(rng);
    forward_kinematics(model, data, q);
    mujoco_at(q);
    for (std::size_t b = 0; b < model.bodies.size(); ++b) {
      const int id = mj_name2id(mj.get(), mjOBJ_BODY, model.bodies[b].name.c_str());
      for (int k = 0; k < 3; ++k) ASSERT_NEAR(data.p_B[b][k], d->xpos[3 * id + k], 1e-12);
      for (int k = 0; k < 9; ++k) ASSERT_NEAR(data.R_B[b](k / 3, k % 3), d->xmat[9 * id + k], 1e-12);
    }
    for (std::size_t g = 0; g < model.geoms.size(); ++g) {
      const int id = mj_name2id(mj.get(), mjOBJ_GEOM, model.geoms[g].name.c_str());
      for (int k = 0; k < 3; ++k) ASSERT_NEAR(data.shapes[g].p[k], d->geom_xpos[3 * id + k], 1e-12);
    }
  }
}

TEST_F(GeometrySimTest, MassPropertiesEqualMujoco) {
  std::mt19937_64 rng(2);
  std::vector<double> dense(static_cast<std::size_t>(mj->nv * mj->nv));
  double worst_M = 0;
  for (int n = 0; n < 500; ++n) {
    const auto q = random_configuration(rng);
    forward_kinematics(model, data, q);
    mujoco_at(q);
    mj_fullM(mj.get(), dense.data(), d->qM);
    for (Side side : {Side::kRight, Side::kLeft}) {
      const ArmMassProperties mp = arm_mass_properties(model, data, side);
      const int ua =
          mj_name2id(mj.get(), mjOBJ_BODY, model.bodies[model.arms[side == Side::kRight ? 0 : 1].upper_arm].name.c_str());
      ASSERT_NEAR(mp.mass, mj->body_subtreemass[ua], 1e-12);
      for (int k = 0; k < 3; ++k) ASSERT_NEAR(mp.com[k], d->subtree_com[3 * ua + k], 1e-12);
      for (int i = 0; i < kArmDof; ++i) {
        for (int j = 0; j < kArmDof; ++j) {
          const double ref = dense[static_cast<std::size_t>(dof(side, i) * mj->nv + dof(side, j))];
          worst_M = std::max(worst_M, std::abs(mp.M(i, j) - ref));
          ASSERT_NEAR(mp.M(i, j), ref, 1e-9) << "M(" << i << ", " << j << ")";
        }
        // gravity: MuJoCo's bias force at rest is exactly the holding torque
        ASSERT_NEAR(mp.gravity[i], d->qfrc_bias[dof(side, i)], 1e-9);
      }
      // parallel-axis consistency between the two inertia tensors
      const Eigen::Vector3d s = data.anchor_B[model.arms[side == Side::kRight ? 0 : 1].joints[0]];
      const Eigen::Vector3d r = mp.com - s;
      const Eigen::Matrix3d shifted =
          mp.inertia_com + mp.mass * (r.squaredNorm() * Eigen::Matrix3d::Identity() - r * r.transpose());
      ASSERT_LE((shifted - mp.inertia_shoulder).cwiseAbs().maxCoeff(), 1e-12);
      ASSERT_LE((mp.inertia_com - mp.inertia_com.transpose()).cwiseAbs().maxCoeff(), 1e-15);
      ASSERT_GT(Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(mp.inertia_com).eigenvalues().minCoeff(), 0.0);
    }
  }
  RecordProperty("worst_M_error", testing::PrintToString(worst_M));
}

// The wrist yaw's holding torque (what the controller's brake feeds forward) against
// MuJoCo: its row of the joint-space inertia times the arm's accelerations plus its bias
// force at rest.
TEST_F(GeometrySimTest, WristYawHoldingTorqueEqualsMujoco) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> acc(-300.0, 300.0);
  std::vector<double> dense(static_cast<std::size_t>(mj->nv * mj->nv));
  for (int n = 0; n < 300; ++n) {
    const auto q = random_configuration(rng);
    forward_kinematics(model, data, q);
    mujoco_at(q);
    mj_fullM(mj.get(), dense.data(), d->qM);
    for (Side side : {Side::kRight, Side::kLeft}) {
      const std::string name = std::string(side == Side::kRight ? "right" : "left") + "_wrist_yaw";
      const int yaw = model.joint_index(name);
      ASSERT_GE(yaw, 0);
      const int dof_yaw = mj->jnt_dofadr[mj_name2id(mj.get(), mjOBJ_JOINT, name.c_str())];
      Eigen::Matrix<double, 6, 1> a;
      for (int k = 0; k < kArmDof; ++k) a[k] = acc(rng);
      double ref = d->qfrc_bias[dof_yaw];
      for (int k = 0; k < kArmDof; ++k) ref += dense[static_cast<std::size_t>(dof_yaw * mj->nv + dof(side, k))] * a[k];
      ASSERT_NEAR(subtree_holding_torque(model, data, yaw, side, a), ref, 1e-9);
    }
  }
}

TEST_F(GeometrySimTest, CoriolisEqualsMujocoRne) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> v(-3.0, 3.0);
  std::vector<double> rne(static_cast<std::size_t>(mj->nv));
  for (int n = 0; n < 300; ++n) {
    const auto q = random_configuration(rng);
    forward_kinematics(model, data, q);
    mujoco_at(q);
    Vec6 qd[2];
    for (Side side : {Side::kRight, Side::kLeft}) {
      for (int k = 0; k < kArmDof; ++k) {
        qd[static_cast<int>(side)][k] = v(rng);
        d->qvel[dof(side, k)] = qd[static_cast<int>(side)][k];
      }
    }
    // MuJoCo's bias forces at this velocity, gravity removed (the rest of the robot is still)
    const double g = mj->opt.gravity[2];
    mj->opt.gravity[2] = 0;
    mj_forward(mj.get(), d.get());
    mj_rne(mj.get(), d.get(), 0, rne.data());
    mj->opt.gravity[2] = g;
    for (Side side : {Side::kRight, Side::kLeft}) {
      const Vec6 h = arm_coriolis(model, data, side, qd[static_cast<int>(side)]);
      for (int k = 0; k < kArmDof; ++k) ASSERT_NEAR(h[k], rne[dof(side, k)], 1e-9) << "joint " << k;
    }
  }
}

TEST_F(GeometrySimTest, CrbaEqualsInverseDynamicsColumnByColumn) {
  std::mt19937_64 rng(4);
  for (int n = 0; n < 300; ++n) {
    forward_kinematics(model, data, random_configuration(rng));
    for (Side side : {Side::kRight, Side::kLeft}) {
      const ArmMassProperties mp = arm_mass_properties(model, data, side);
      for (int j = 0; j < kArmDof; ++j) {
        const Vec6 col = arm_inverse_dynamics(model, data, side, Vec6::Zero(), Vec6::Unit(j), false);
        ASSERT_LE((col - mp.M.col(j)).cwiseAbs().maxCoeff(), 1e-12) << "column " << j;
      }
      // and gravity from the same recursion
      const Vec6 g = arm_inverse_dynamics(model, data, side, Vec6::Zero(), Vec6::Zero(), true);
      ASSERT_LE((g - mp.gravity).cwiseAbs().maxCoeff(), 1e-12);
    }
  }
}

TEST_F(GeometrySimTest, MassPropertiesEqualKdlChainDynParam) {
  std::mt19937_64 rng(5);
  for (int n = 0; n < 200; ++n) {
    auto q = random_configuration(rng);
    for (const char* yaw : {"right_wrist_yaw", "left_wrist_yaw"}) q[model.config_index(yaw)] = 0.0;
    forward_kinematics(model, data, q);
    for (Side side : {Side::kRight, Side::kLeft}) {
      auto kdl = peers::KdlArmDynamics::from_geometry(model, data, side);
      ArmAngles a{};
      for (int k = 0; k < kArmDof; ++k) a[k] = q[model.joints[model.arms[side == Side::kRight ? 0 : 1].joints[k]].qpos];
      const ArmMassProperties mp = arm_mass_properties(model, data, side);
      Eigen::Matrix<double, 6, 6> Mk = kdl->mass(a);
      for (int k = 0; k < kArmDof; ++k) Mk(k, k) += model.joints[model.arms[side == Side::kRight ? 0 : 1].joints[k]].armature;
      ASSERT_LE((Mk - mp.M).cwiseAbs().maxCoeff(), 1e-9);
      // KDL's JntToGravity, like ulna's g(q), is the torque that holds the arm
      ASSERT_LE((kdl->gravity(a) - mp.gravity).cwiseAbs().maxCoeff(), 1e-9);
      const Vec6 qd = Vec6::Random();
      ASSERT_LE((kdl->coriolis(a, qd) - arm_coriolis(model, data, side, qd)).cwiseAbs().maxCoeff(), 1e-9);
    }
  }
}

TEST_F(GeometrySimTest, InterferenceEqualsBruteForceFcl) {
  peers::FclPairs fcl(model);
  std::mt19937_64 rng(6);
  std::vector<DistanceResult> brute;
  const InterferenceOptions opt{0.05};
  for (int n = 0; n < 300; ++n) {
    forward_kinematics(model, data, random_configuration(rng));
    check_interference(model, data, opt);
    fcl.all_pairs(data, brute);
    std::array<double, kCategories> fcl_min;
    fcl_min.fill(std::numeric_limits<double>::infinity());
    for (std::size_t i = 0; i < model.pairs.size(); ++i) {
      const auto& p = model.pairs[i];
      const auto& r = data.pairs[i];
      auto& m = fcl_min[static_cast<int>(p.category)];
      m = std::min(m, brute[i].distance);
      if (!r.exact) {
        ASSERT_LE(r.distance, brute[i].distance + 1e-9) << "a lower bound must not exceed the distance";
        ASSERT_GE(r.distance, opt.margin);
        continue;
      }
      const auto ta = model.geoms[p.a].shape.type, tb = model.geoms[p.b].shape.type;
      const bool curved_vs_box = (ta == ShapeType::kBox) != (tb == ShapeType::kBox);
      if (r.distance > 1e-6) {  // FCL's unsigned distance is 0 for overlapping shapes
        ASSERT_NEAR(r.distance, brute[i].distance, curved_vs_box ? 2e-7 : 1e-9)
            << model.geoms[p.a].name << " / " << model.geoms[p.b].name;
      } else if (r.distance < -1e-6) {
        ASSERT_TRUE(fcl.collide(data.shapes[p.a], data.shapes[p.b]));
      }
    }
    for (int c = 0; c < kCategories; ++c) {
      if (data.min_distance[c] > 1e-6) {
        ASSERT_NEAR(data.min_distance[c], fcl_min[c], 2e-7) << to_string(static_cast<Category>(c));
      }
      if (data.min_distance[c] < -1e-6) {
        ASSERT_LE(fcl_min[c], 0.0);  // FCL's unsigned distance reports an overlap as 0 or -1
      }
    }
  }
}

TEST_F(GeometrySimTest, WitnessPointsLieOnTheGeomSurfaces) {
  std::mt19937_64 rng(7);
  auto surface = [](const Shape& s, const Eigen::Vector3d& x) {
    const Eigen::Vector3d q = s.R.transpose() * (x - s.p);
    if (s.type == ShapeType::kBox) {
      const Eigen::Vector3d e = q.cwiseAbs() - s.size;
      return std::abs(e.cwiseMax(0.0).norm() + std::min(e.maxCoeff(), 0.0));
    }
    const double hl = s.type == ShapeType::kCapsule ? s.size[1] : 0.0;
    return std::abs((q - Eigen::Vector3d(0, 0, std::clamp(q.z(), -hl, hl))).norm() - s.size[0]);
  };
  int checked = 0;
  for (int n = 0; n < 300; ++n) {
    forward_kinematics(model, data, random_configuration(rng));
    check_interference(model, data, InterferenceOptions{0.2});
    for (std::size_t i = 0; i < model.pairs.size(); ++i) {
      if (!data.pairs[i].exact) continue;
      ASSERT_LE(surface(data.shapes[model.pairs[i].a], data.pairs[i].p_a), 1e-9);
      ASSERT_LE(surface(data.shapes[model.pairs[i].b], data.pairs[i].p_b), 1e-9);
      ++checked;
    }
  }
  EXPECT_GT(checked, 1000);
}

TEST_F(GeometrySimTest, KnownConfigurations) {
  const InterferenceOptions opt;
  // neutral: arms hanging, hands open
  forward_kinematics(model, data, sim::default_configuration(mj.get()));
  check_interference(model, data, opt);
  for (int c = 0; c < kCategories; ++c) EXPECT_GT(data.min_distance[c], 0.05) << to_string(static_cast<Category>(c));
  EXPECT_EQ(data.colliding_pairs, 0);
  // forearms crossed in front of the chest
  forward_kinematics(model, data,
                     named({{"shoulder_pitch", -0.6}, {"shoulder_roll", 0.15}, {"shoulder_yaw", 1.4}, {"elbow", -1.57}}));
  check_interference(model, data, opt);
  EXPECT_LT(data.min_distance[static_cast<int>(Category::kArmArm)], 0.0);
  EXPECT_GT(data.min_distance[static_cast<int>(Category::kHandHand)], 0.0);
  // hands clasped in front of the body
  forward_kinematics(model, data, named({{"shoulder_pitch", -0.9}, {"shoulder_roll", 0.6}, {"elbow", -1.4}}));
  check_interference(model, data, opt);
  EXPECT_LT(data.min_distance[static_cast<int>(Category::kHandHand)], 0.0);
}

TEST_F(GeometrySimTest, AgreesWithMujocoCollisionDetection) {
  // Random configurations, and many near the crossing and clasping poses where contacts are.
  std::mt19937_64 rng(8);
  std::normal_distribution<double> jitter(0.0, 0.25);
  int mujoco_penetrations = 0, ours = 0;
  for (int n = 0; n < 600; ++n) {
    std::vector<double> q =
        n % 3 == 0   ? random_configuration(rng)
        : n % 3 == 1 ? named({{"shoulder_pitch", -0.6}, {"shoulder_roll", 0.15}, {"shoulder_yaw", 1.4}, {"elbow", -1.57}})
                     : named({{"shoulder_pitch", -0.9}, {"shoulder_roll", 0.6}, {"elbow", -1.4}});
    if (n % 3 != 0) {
      for (const auto& j : model.joints) {
        const int id = mj_name2id(mj.get(), mjOBJ_JOINT, j.name.c_str());
        q[j.qpos] = std::clamp(q[j.qpos] + jitter(rng), mj->jnt_range[2 * id], mj->jnt_range[2 * id + 1]);
      }
    }
    forward_kinematics(model, data, q);
    check_interference(model, data, InterferenceOptions{0.0});
    mujoco_at(q);
    // MuJoCo's robot-robot penetrations (margin 0: it lists touching and overlapping pairs)
    std::vector<std::pair<int, int>> mj_pairs;
    for (int c = 0; c < d->ncon; ++c) {
      if (d->contact[c].dist >= -1e-6) continue;
      mj_pairs.emplace_back(std::min(d->contact[c].geom1, d->contact[c].geom2),
                            std::max(d->contact[c].geom1, d->contact[c].geom2));
    }
    for (std::size_t i = 0; i < model.pairs.size(); ++i) {
      const auto& p = model.pairs[i];
      int ga = mj_name2id(mj.get(), mjOBJ_GEOM, model.geoms[p.a].name.c_str());
      int gb = mj_name2id(mj.get(), mjOBJ_GEOM, model.geoms[p.b].name.c_str());
      if (ga > gb) std::swap(ga, gb);
      const bool mj_hit = std::find(mj_pairs.begin(), mj_pairs.end(), std::pair{ga, gb}) != mj_pairs.end();
      const double dist = data.pairs[i].distance;
      if (mj_hit) {
        ++mujoco_penetrations;
        ASSERT_LT(dist, 1e-6) << "MuJoCo finds " << model.geoms[p.a].name << " / " << model.geoms[p.b].name
                              << " penetrating; ulna says " << dist;
      }
      if (dist < -1e-6) {
        ++ours;
        ASSERT_TRUE(mj_hit) << "ulna reports " << model.geoms[p.a].name << " / " << model.geoms[p.b].name << " at " << dist
                            << "; MuJoCo does not";
      }
    }
    // and MuJoCo finds no robot-robot contact on a pair ulna does not check
    for (const auto& [ga, gb] : mj_pairs) {
      const int b1 = mj->geom_bodyid[ga], b2 = mj->geom_bodyid[gb];
      if (!sim::is_robot_body(mj.get(), b1) || !sim::is_robot_body(mj.get(), b2)) continue;
      const int ia = model.geom_index(mj_id2name(mj.get(), mjOBJ_GEOM, ga));
      const int ib = model.geom_index(mj_id2name(mj.get(), mjOBJ_GEOM, gb));
      const bool known = std::any_of(model.pairs.begin(), model.pairs.end(),
                                     [&](const auto& p) { return (p.a == ia && p.b == ib) || (p.a == ib && p.b == ia); });
      ASSERT_TRUE(known) << mj_id2name(mj.get(), mjOBJ_GEOM, ga) << " / " << mj_id2name(mj.get(), mjOBJ_GEOM, gb);
    }
  }
  EXPECT_GT(mujoco_penetrations, 100) << "the test should exercise penetrating configurations";
  RecordProperty("mujoco_penetrations", mujoco_penetrations);
  RecordProperty("ulna_penetrations", ours);
}

// Any robot's arms (docs/arm_chains.md): Unitree H1's four joints (absent q5, q6) and G1's five
// and its wrist pitch, each joint in a body of its own. The mass properties and the Coriolis
// torques the controller schedules with equal MuJoCo's own, joint for joint; an absent joint
// is a unit inertia that nothing couples to.
TEST(GeometrySimAnyRobot, ArmDynamicsOfUnitreeH1AndG1EqualMujoco) {
  for (const char* robot : {"unitree_h1", "unitree_g1"}) {
    const sim::ModelPtr mj = sim::load_model(std::string(ULNA_MODEL_DIR) + "/" + robot + "/scene.xml");
    const sim::DataPtr d(mj_makeData(mj.get()));
    const GeometryModel model = sim::geometry_model_from_mujoco(mj.get());
    GeometryData data = make_data(model);
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<double> v(-3.0, 3.0);
    std::vector<double> dense(static_cast<std::size_t>(mj->nv * mj->nv)), rne(static_cast<std::size_t>(mj->nv));
    int present = 0;
    for (int n = 0; n < 200; ++n) {
      std::vector<double> q = sim::default_configuration(mj.get());
      for (const auto& j : model.joints) {
        const int id = mj_name2id(mj.get(), mjOBJ_JOINT, j.name.c_str());
        q[j.qpos] = std::uniform_real_distribution<double>(mj->jnt_range[2 * id], mj->jnt_range[2 * id + 1])(rng);
      }
      forward_kinematics(model, data, q);
      mj_resetData(mj.get(), d.get());
      std::copy(q.begin(), q.end(), d->qpos);
      mj_forward(mj.get(), d.get());
      mj_fullM(mj.get(), dense.data(), d->qM);
      std::array<Vec6, 2> qd{};
      for (int s = 0; s < 2; ++s) {
        const Side side = s == 0 ? Side::kRight : Side::kLeft;
        const auto& arm = model.arms[s];
        auto dof = [&](int k) {
          return mj->jnt_dofadr[mj_name2id(mj.get(), mjOBJ_JOINT, model.joints[arm.joints[k]].name.c_str())];
        };
        const ArmMassProperties mp = arm_mass_properties(model, data, side);
        const int ua = mj_name2id(mj.get(), mjOBJ_BODY, model.bodies[arm.upper_arm].name.c_str());
        ASSERT_NEAR(mp.mass, mj->body_subtreemass[ua], 1e-12) << robot;
        for (int i = 0; i < kArmDof; ++i) {
          if (arm.joints[i] < 0) {
            for (int j = 0; j < kArmDof; ++j) ASSERT_EQ(mp.M(i, j), i == j ? 1.0 : 0.0) << robot << " absent joint " << i;
            ASSERT_EQ(mp.gravity[i], 0.0);
            continue;
          }
          ++present;
          for (int j = 0; j < kArmDof; ++j) {
            if (arm.joints[j] < 0) continue;
            ASSERT_NEAR(mp.M(i, j), dense[static_cast<std::size_t>(dof(i) * mj->nv + dof(j))], 1e-9)
                << robot << " M(" << i << ", " << j << ")";
          }
          ASSERT_NEAR(mp.gravity[i], d->qfrc_bias[dof(i)], 1e-9) << robot << " gravity " << i;
          qd[s][i] = v(rng);
          d->qvel[dof(i)] = qd[s][i];
        }
      }
      const double g = mj->opt.gravity[2];
      mj->opt.gravity[2] = 0;
      mj_forward(mj.get(), d.get());
      mj_rne(mj.get(), d.get(), 0, rne.data());
      mj->opt.gravity[2] = g;
      for (int s = 0; s < 2; ++s) {
        const auto& arm = model.arms[s];
        const Vec6 h = arm_coriolis(model, data, s == 0 ? Side::kRight : Side::kLeft, qd[s]);
        for (int k = 0; k < kArmDof; ++k) {
          if (arm.joints[k] < 0) {
            ASSERT_EQ(h[k], 0.0);
            continue;
          }
          const int dk = mj->jnt_dofadr[mj_name2id(mj.get(), mjOBJ_JOINT, model.joints[arm.joints[k]].name.c_str())];
          ASSERT_NEAR(h[k], rne[dk], 1e-9) << robot << " Coriolis " << k;
        }
      }
    }
    EXPECT_GT(present, 0);
  }
}

}  // namespace
}  // namespace ulna::geometry

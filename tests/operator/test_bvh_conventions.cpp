// Motion capture from any skeleton: the same motion written with other rest poses, bone-axis
// conventions, rotation orders, units, position channels and naming schemes imports to the
// same robot motion; the bones are found by name; the units from the skeleton's size.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <numbers>
#include <random>
#include <sstream>
#include <string>

#include "io/bvh.hpp"
#include "ulna/operator.hpp"

namespace ulna::io {
namespace {

const std::string kFile = std::string(ULNA_SOURCE_DIR) + "/data/bvh/test_arms.bvh";
constexpr double kDeg = std::numbers::pi / 180.0;

/// A way of writing the same motion down.
struct Convention {
  std::string name;
  std::function<Eigen::Matrix3d(const std::string& joint)> bone_axes;  ///< Q_j: the bone's frame in the original one
  std::string order;                                                   ///< rotation channels, e.g. "ZXY"
  double units_per_cmu = 1.0;                                          ///< file units per CMU unit
  bool positions_everywhere = false;                                   ///< position channels on every joint
  std::map<std::string, std::string> rename;                           ///< original name -> this file's
  Eigen::Matrix3d world = Eigen::Matrix3d::Identity();                 ///< the file's world in the original's (Z up: Rx(90))
};

Eigen::Matrix3d axis(char a, double rad) { return Eigen::AngleAxisd(rad, Eigen::Vector3d::Unit(a - 'X')).toRotationMatrix(); }

/// Euler angles [deg] of R for rotations about `order`'s axes composed in that order.
Eigen::Vector3d euler(const Eigen::Matrix3d& R, const std::string& order) {
  const Eigen::Vector3d e = R.eulerAngles(order[0] - 'X', order[1] - 'X', order[2] - 'X');
  return e / kDeg;
}

/// The BVH text of motion `b` (CMU units) written with convention c: new bone frames
/// R'_j = R_j Q_j, so offsets become Q_parent^T o_j and local rotations Q_parent^T L_j Q_j.
std::string write(const Bvh& b, const Convention& c) {
  std::vector<Eigen::Matrix3d> Q(b.joints.size());
  for (std::size_t j = 0; j < b.joints.size(); ++j) Q[j] = c.bone_axes(b.joints[j].name);
  auto name = [&](std::size_t j) {
    const auto it = c.rename.find(b.joints[j].name);
    return it == c.rename.end() ? b.joints[j].name : it->second;
  };
  auto q_parent = [&](std::size_t j) { return b.joints[j].parent < 0 ? Eigen::Matrix3d::Identity() : Q[b.joints[j].parent]; };
  auto offset = [&](std::size_t j) -> Eigen::Vector3d {
    return c.units_per_cmu * (q_parent(j).transpose() * b.joints[j].offset);
  };
  std::ostringstream s;
  s.precision(17);
  s << "HIERARCHY\n";
  std::vector<int> open;
  const std::string rot = std::string(1, c.order[0]) + "rotation " + c.order[1] + "rotation " + c.order[2] + "rotation";
  for (std::size_t j = 0; j < b.joints.size(); ++j) {
    while (!open.empty() && open.back() != b.joints[j].parent) {
      s << "}\n";
      open.pop_back();
    }
    const bool pos = b.joints[j].parent < 0 || c.positions_everywhere;
    const Eigen::Vector3d o = pos ? Eigen::Vector3d::Zero() : offset(j);
    s << (b.joints[j].parent < 0 ? "ROOT " : "JOINT ") << name(j) << "\n{\n  OFFSET " << o.x() << " " << o.y() << " " << o.z()
      << "\n  CHANNELS " << (pos ? "6 Xposition Yposition Zposition " : "3 ") << rot << "\n";
    if (b.joints[j].has_end_site) {
      const Eigen::Vector3d e = c.units_per_cmu * (Q[j].transpose() * b.joints[j].end_site);
      s << "  End Site\n  {\n    OFFSET " << e.x() << " " << e.y() << " " << e.z() << "\n  }\n";
    }
    open.push_back(static_cast<int>(j));
  }
  for (; !open.empty(); open.pop_back()) s << "}\n";
  s << "MOTION\nFrames: " << b.frames.size() << "\nFrame Time: " << b.frame_time << "\n";
  std::vector<Eigen::Matrix3d> R;
  std::vector<Eigen::Vector3d> p;
  for (std::size_t k = 0; k < b.frames.size(); ++k) {
    b.pose(k, R, p);
    for (std::size_t j = 0; j < b.joints.size(); ++j) {
      const int par = b.joints[j].parent;
      if (par < 0 || c.positions_everywhere) {
        const Eigen::Vector3d t = par < 0 ? Eigen::Vector3d(c.units_per_cmu * (c.world * p[j])) : offset(j);
        s << t.x() << " " << t.y() << " " << t.z() << " ";
      }
      const Eigen::Matrix3d L = par < 0 ? Eigen::Matrix3d(c.world * R[j] * Q[j])
                                        : Eigen::Matrix3d(Q[par].transpose() * R[par].transpose() * R[j] * Q[j]);
      const Eigen::Vector3d e = euler(L, c.order);
      s << e.x() << " " << e.y() << " " << e.z() << (j + 1 < b.joints.size() ? " " : "\n");
    }
  }
  return s.str();
}

/// Posture retargeting of every tracker sample onto the seed's arm: the joint angles per sample.
std::vector<ArmAngles> retargeted(const BvhImport& imp) {
  std::array<ArmParams, 2> robot;
  robot[1].side = Side::kLeft;
  std::array<ArmIkSolver, 2> ik = {ArmIkSolver(robot[0]), ArmIkSolver(robot[1])};
  std::optional<Pose> chest;
  const OperatorEvent* torso = nullptr;
  std::vector<ArmAngles> out;
  for (const auto& e : imp.session.events) {
    if (e.type == OperatorEvent::Type::kTorso) {
      chest = e.torso;
      torso = &e;
      continue;
    }
    const op::RetargetResult r =
        op::retarget(imp.op, e.side, robot[e.side], e.tracker.X_ST, chest, {}, measured_shoulder(torso, e.side));
    out.push_back(ik[e.side].solve(r.X_ST).q);
  }
  return out;
}

BvhImport import_text(const std::string& text, const BvhImportOptions& o = {}) {
  std::istringstream in(text);
  return import_bvh(read_bvh(in, "test.bvh", text.size()), o);
}

std::map<std::string, std::string> names(const std::string& spine, const std::string& clavicle, const std::string& upper,
                                         const std::string& fore, const std::string& hand, bool suffix_side) {
  auto side = [&](const std::string& part, bool right) {
    const std::string s = right ? "R" : "L";
    return suffix_side ? part + "_" + s : s + part;
  };
  std::map<std::string, std::string> m{{"Spine1", spine}};
  for (bool right : {true, false}) {
    const std::string o = right ? "Right" : "Left";
    m[o + "Shoulder"] = side(clavicle, right);
    m[o + "Arm"] = side(upper, right);
    m[o + "ForeArm"] = side(fore, right);
    m[o + "Hand"] = side(hand, right);
  }
  return m;
}

/// Five ways of writing the test clip: rest poses (T, A, lying, random), bone axes, rotation
/// orders, units, position channels and naming schemes.
std::vector<Convention> five_conventions(const Bvh& original) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-std::numbers::pi, std::numbers::pi);
  std::map<std::string, Eigen::Matrix3d> random_axes;
  for (const auto& j : original.joints) random_axes[j.name] = (axis('Z', u(rng)) * axis('X', u(rng)) * axis('Y', u(rng)));
  std::map<std::string, std::string> mixamo;
  for (const auto& j : original.joints) mixamo[j.name] = "mixamorig:" + j.name;
  std::map<std::string, std::string> wrists = {{"Spine1", "Chest"}};
  for (const char* o : {"Right", "Left"}) {
    wrists[std::string(o) + "Shoulder"] = std::string(o) + "Collar";
    wrists[std::string(o) + "Arm"] = std::string(o) + "Shoulder";  // the shoulder joint is the upper arm's
    wrists[std::string(o) + "ForeArm"] = std::string(o) + "Elbow";
    wrists[std::string(o) + "Hand"] = std::string(o) + "Wrist";
  }
  const std::vector<Convention> conventions = {
      {"bones along X, mixamo names, XYZ", [](const std::string&) { return axis('Z', 90 * kDeg); }, "XYZ", 1.0, false, mixamo},
      {"a lying rest pose, UpperArm_R names, in cm, YZX",
       [](const std::string& j) { return j == "Hips" ? axis('X', -90 * kDeg) : Eigen::Matrix3d::Identity(); }, "YZX",
       0.056444 / 0.01, false, names("Chest", "Clavicle", "UpperArm", "LowerArm", "Hand", true)},
      {"an A-pose, DAZ names (rShldr), positions on every joint, ZYX",
       [](const std::string& j) {
         return j == "RightArm" ? axis('Z', 45 * kDeg) : j == "LeftArm" ? axis('Z', -45 * kDeg) : Eigen::Matrix3d::Identity();
       },
       "ZYX", 1.0, true,
       [] {
         auto m = names("chest", "Collar", "Shldr", "ForeArm", "Hand", false);
         for (auto& [k, v] : m) v[0] = static_cast<char>(std::tolower(v[0]));  // rShldr, lForeArm
         return m;
       }()},
      {"random bone axes, RightShoulder/RightElbow/RightWrist names, in mm, XZY",
       [random_axes](const std::string& j) { return random_axes.at(j); }, "XZY", 0.056444 / 0.001, false, wrists},
      {"random bone axes, R_UpperArm names, inches, ZXY, positions everywhere",
       [random_axes](const std::string& j) { return random_axes.at(j).transpose(); }, "ZXY", 0.056444 / 0.0254, true,
       names("Chest", "Clavicle", "UpperArm", "Forearm", "Hand", false)},
  };
  return conventions;
}

TEST(BvhConventions, TheSameMotionWrittenFiveWaysImportsToTheSameRobotJoints) {
  const Bvh original = read_bvh(kFile);
  const std::vector<ArmAngles> reference = retargeted(import_bvh(original));
  for (const auto& c : five_conventions(original)) {
    const BvhImport imp = import_text(write(original, c));
    const std::vector<ArmAngles> q = retargeted(imp);
    ASSERT_EQ(q.size(), reference.size()) << c.name;
    double worst = 0;
    for (std::size_t i = 0; i < q.size(); ++i) {
      for (int k = 0; k < kTrackedDof; ++k)
        worst = std::max(worst, std::abs(std::remainder(q[i][k] - reference[i][k], 2 * std::numbers::pi)));
    }
    EXPECT_LE(worst, 1e-9) << c.name << ": the robot's joints [rad]";
    EXPECT_NEAR(imp.units.scale * c.units_per_cmu, 0.056444, 1e-9) << c.name << ": the units found (" << imp.units.unit << ")";
    RecordProperty(c.name, testing::PrintToString(worst));
  }
}

double angle(const Eigen::Vector3d& a, const Eigen::Vector3d& b) { return std::atan2(a.cross(b).norm(), a.dot(b)); }

/// Measured independently of the importer, from where the original clip's joints are: the
/// anatomical chest frame (up from the hips to the chest, left from the right to the left
/// shoulder) and, in it, the upper arm's direction and the elbow's flexion.
TEST(BvhConventions, TheChestFrameIsTheAnatomicalOneAndTheRobotsArmsFollowThePersons) {
  const Bvh original = read_bvh(kFile);
  const Eigen::Matrix3d P = bvh_to_ulna();  // this clip faces +Z
  auto at = [&](std::size_t k, const char* joint) {
    std::vector<Eigen::Matrix3d> R;
    std::vector<Eigen::Vector3d> p;
    original.pose(k, R, p);
    return Eigen::Vector3d(P * p[original.joint_index(joint)]);
  };
  auto anatomical = [&](std::size_t k) {  // up along the spine, left along the shoulders made orthogonal to it
    const Eigen::Vector3d up = (at(k, "Spine1") - at(k, "Hips")).normalized();
    Eigen::Vector3d left = at(k, "LeftArm") - at(k, "RightArm");
    left = (left - left.dot(up) * up).normalized();
    Eigen::Matrix3d C;
    C << left.cross(up), left, up;
    return C;
  };
  std::array<ArmParams, 2> robot;
  robot[1].side = Side::kLeft;
  std::array<ArmIkSolver, 2> ik = {ArmIkSolver(robot[0]), ArmIkSolver(robot[1])};
  for (const auto& c : five_conventions(original)) {
    const BvhImport imp = import_text(write(original, c));
    double worst_chest = 0, worst_dir = 0, worst_flex = 0, worst_step = 0, at_reference = 0;
    std::optional<Pose> chest;
    const OperatorEvent* torso = nullptr;
    std::array<std::optional<ArmAngles>, 2> last;
    for (const auto& e : imp.session.events) {
      const std::size_t k = static_cast<std::size_t>(std::lround(e.t / original.frame_time));
      if (e.type == OperatorEvent::Type::kTorso) {
        chest = e.torso;
        torso = &e;
        const double d = rotation_distance(e.torso.R, anatomical(k));
        worst_chest = std::max(worst_chest, d);
        if (k == imp.reference_frame) at_reference = d;
        continue;
      }
      const IkResult q = ik[e.side].solve(
          op::retarget(imp.op, e.side, robot[e.side], e.tracker.X_ST, chest, {}, measured_shoulder(torso, e.side)).X_ST);
      ASSERT_EQ(q.status, IkStatus::kOk) << c.name;
      const std::string side = e.side == 0 ? "Right" : "Left";
      const Eigen::Matrix3d R_WC = chest->R;  // the person's arm in the chest frame ulna uses
      const Eigen::Vector3d sh = at(k, (side + "Arm").c_str()), el = at(k, (side + "ForeArm").c_str()),
                            wr = at(k, (side + "Hand").c_str());
      const ArmFrames f = forward_kinematics(robot[e.side], q.q);
      worst_dir = std::max(worst_dir, angle(f.elbow.p, R_WC.transpose() * (el - sh)));
      worst_flex = std::max(worst_flex, std::abs(angle(f.elbow.p, f.hand.p - f.elbow.p) - angle(el - sh, wr - el)));
      if (last[e.side]) {
        for (int j = 0; j < 4; ++j) worst_step = std::max(worst_step, std::abs(q.q[j] - (*last[e.side])[j]));
      }
      last[e.side] = q.q;
    }
    EXPECT_LE(at_reference, 1e-9) << c.name << ": at the reference frame the chest frame is the anatomical one";
    EXPECT_LE(worst_chest, 1e-9) << c.name << ": and in every frame";
    EXPECT_LE(imp.chest_drift, 10 * kDeg) << c.name << ": the frame the chest bone would carry stays near it";
    EXPECT_LE(worst_dir, 0.5 * kDeg) << c.name << ": the upper arm's direction";
    EXPECT_LE(worst_flex, 0.5 * kDeg) << c.name << ": the elbow's flexion";
    EXPECT_LE(worst_step, 0.2) << c.name << ": no shoulder or elbow step between frames";
    RecordProperty(c.name + " chest_deg", testing::PrintToString(worst_chest / kDeg));
    RecordProperty(c.name + " carried_drift_deg", testing::PrintToString(imp.chest_drift / kDeg));
    RecordProperty(c.name + " upper_arm_deg", testing::PrintToString(worst_dir / kDeg));
    RecordProperty(c.name + " flexion_deg", testing::PrintToString(worst_flex / kDeg));
  }
}

TEST(BvhConventions, AFileWithZUpImportsStandingAndTheUpAxisCanBeGiven) {
  const Bvh original = read_bvh(kFile);
  const std::vector<ArmAngles> reference = retargeted(import_bvh(original));
  Convention z_up{"Z up", [](const std::string&) { return Eigen::Matrix3d::Identity(); }, "ZXY", 1.0, false, {}};
  z_up.world = axis('X', 90 * kDeg);  // the original's Y (up) becomes the file's Z
  const BvhImport imp = import_text(write(original, z_up));
  EXPECT_EQ(imp.up.name, "+z") << imp.up.from;
  const std::vector<ArmAngles> q = retargeted(imp);
  ASSERT_EQ(q.size(), reference.size());
  double worst = 0;
  for (std::size_t i = 0; i < q.size(); ++i) {
    for (int k = 0; k < kTrackedDof; ++k)
      worst = std::max(worst, std::abs(std::remainder(q[i][k] - reference[i][k], 2 * std::numbers::pi)));
  }
  EXPECT_LE(worst, 1e-9);
  for (const auto& e : imp.session.events) {
    if (e.type == OperatorEvent::Type::kTorso) {
      ASSERT_GT(e.torso.R(2, 2), 0.9) << "the chest stands up in ulna's world";
    }
  }
  BvhImportOptions as_y;  // told the file is Y up, the person lies on the floor
  as_y.up = "y";
  const BvhImport lying = import_text(write(original, z_up), as_y);
  EXPECT_EQ(lying.up.from, "--up");
  EXPECT_LT(std::abs(lying.session.events.front().torso.R(2, 2)), 0.2);
  EXPECT_THROW(import_text(write(original, z_up),
                           [] {
                             BvhImportOptions o;
                             o.up = "w";
                             return o;
                           }()),
               std::runtime_error);
}

TEST(BvhConventions, AbsurdChannelValuesAreRefusedWithTheirLine) {
  const Bvh original = read_bvh(kFile);
  Convention plain{"plain", [](const std::string&) { return Eigen::Matrix3d::Identity(); }, "ZXY", 1.0, false, {}};
  const std::string text = write(original, plain);
  const std::size_t motion = text.find("Frame Time:");
  const std::size_t row = text.find('\n', motion) + 1;  // the first frame: root position, then rotations
  for (const char* value : {"1e300", "-2e7"}) {
    std::string bad = text;
    bad.replace(row, bad.find(' ', row) - row, value);
    try {
      import_text(bad);
      FAIL() << value;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("frame 0, channel 1: a position of"), std::string::npos) << e.what();
    }
  }
  std::string spin = text;
  const std::size_t third = spin.find(' ', spin.find(' ', spin.find(' ', row) + 1) + 1) + 1;  // the fourth value: a rotation
  spin.replace(third, spin.find(' ', third) - third, "1e20");
  EXPECT_THROW(import_text(spin), std::runtime_error);
}

TEST(BvhConventions, BonesAreFoundByTheirNamesCommonSchemes) {
  const Bvh original = read_bvh(kFile);
  auto bones_of = [&](const std::map<std::string, std::string>& rename) {
    Convention c{"", [](const std::string&) { return Eigen::Matrix3d::Identity(); }, "ZXY", 1.0, false, rename};
    std::istringstream in(write(original, c));
    const Bvh b = read_bvh(in, "test.bvh", 1u << 30);
    const BvhBones bones = find_bones(b, {});
    std::map<std::string, std::string> got(bones.matched.begin(), bones.matched.end());
    return got;
  };
  auto cmu = bones_of({});
  EXPECT_EQ(cmu["right_upper_arm"], "RightArm");
  EXPECT_EQ(cmu["right_forearm"], "RightForeArm");
  EXPECT_EQ(cmu["left_hand"], "LeftHand");
  EXPECT_EQ(cmu["chest"], "Spine1") << "where the arms meet";
  EXPECT_EQ(cmu["hips"], "Hips");
  auto unity = bones_of(names("Chest", "Clavicle", "UpperArm", "LowerArm", "Hand", true));
  EXPECT_EQ(unity["right_upper_arm"], "UpperArm_R");
  EXPECT_EQ(unity["left_forearm"], "LowerArm_L");
  auto daz = bones_of(names("chest", "collar", "shldr", "forearm", "hand", false));
  EXPECT_EQ(daz["right_upper_arm"], "Rshldr");
  EXPECT_EQ(daz["left_hand"], "Lhand");
  std::map<std::string, std::string> sew = {{"RightArm", "right_shoulder"},    {"RightForeArm", "right-elbow"},
                                            {"RightHand", "RIGHT_WRIST"},      {"LeftArm", "left_shoulder"},
                                            {"LeftForeArm", "left-elbow"},     {"LeftHand", "LEFT_WRIST"},
                                            {"RightShoulder", "right_collar"}, {"LeftShoulder", "left_collar"}};
  auto joints = bones_of(sew);
  EXPECT_EQ(joints["right_upper_arm"], "right_shoulder");
  EXPECT_EQ(joints["right_forearm"], "right-elbow");
  EXPECT_EQ(joints["left_hand"], "LEFT_WRIST");
  // the flags override; a skeleton without hands says what it looked for
  BvhImportOptions o;
  o.right_hand = "RightForeArm";
  o.right_forearm = "RightArm";
  o.right_arm = "RightShoulder";
  EXPECT_EQ(find_bones(original, o).hand[0], original.joint_index("RightForeArm"));
  std::istringstream none(
      "HIERARCHY\nROOT Hips\n{\nCHANNELS 3 Xrotation Yrotation Zrotation\nJOINT Spine\n{\nOFFSET 0 1 0\n}\n}\n"
      "MOTION\nFrames: 1\nFrame Time: 0.1\n0 0 0\n");
  const Bvh no_arms = read_bvh(none, "x.bvh", 200);
  try {
    find_bones(no_arms, {});
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("has no right hand: looked for right-side bones named like Hand or Wrist"),
              std::string::npos)
        << e.what();
  }
}

TEST(BvhConventions, TheUnitsComeFromTheSkeletonsHeight) {
  // a standing person 1.96 m tall along the bones (head top to toe), written in cm, m and
  // inches: a head with its end site, two legs
  auto person = [](double units_per_m) {
    auto v = [&](double x, double y, double z) {
      std::ostringstream s;
      s << x * units_per_m << " " << y * units_per_m << " " << z * units_per_m;
      return s.str();
    };
    std::string t =
        "HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\nCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n";
    t += "JOINT Spine\n{\nOFFSET " + v(0, 0.25, 0) + "\nCHANNELS 3 Zrotation Xrotation Yrotation\n";
    t += "JOINT Neck\n{\nOFFSET " + v(0, 0.30, 0) + "\nCHANNELS 3 Zrotation Xrotation Yrotation\n";
    t += "JOINT Head\n{\nOFFSET " + v(0, 0.10, 0) + "\nCHANNELS 3 Zrotation Xrotation Yrotation\nEnd Site\n{\nOFFSET " +
         v(0, 0.20, 0) + "\n}\n}\n}\n";
    for (const char* side : {"Right", "Left"}) {
      const double x = side[0] == 'R' ? -1 : 1;
      t +=
          std::string("JOINT ") + side + "Arm\n{\nOFFSET " + v(0.2 * x, 0.25, 0) + "\nCHANNELS 3 Zrotation Xrotation Yrotation\n";
      t += std::string("JOINT ") + side + "ForeArm\n{\nOFFSET " + v(0.3 * x, 0, 0) +
           "\nCHANNELS 3 Zrotation Xrotation Yrotation\n";
      t += std::string("JOINT ") + side + "Hand\n{\nOFFSET " + v(0.25 * x, 0, 0) + "\nCHANNELS 3 Zrotation Xrotation Yrotation\n";
      t += "End Site\n{\nOFFSET " + v(0.1 * x, 0, 0) + "\n}\n}\n}\n}\n";
    }
    t += "}\n";  // Spine
    for (const char* side : {"Right", "Left"}) {
      const double x = side[0] == 'R' ? -1 : 1;
      t += std::string("JOINT ") + side + "UpLeg\n{\nOFFSET " + v(0.1 * x, 0, 0) + "\nCHANNELS 3 Zrotation Xrotation Yrotation\n";
      t += std::string("JOINT ") + side + "Leg\n{\nOFFSET " + v(0, -0.45, 0) + "\nCHANNELS 3 Zrotation Xrotation Yrotation\n";
      t += "JOINT " + std::string(side) + "Foot\n{\nOFFSET " + v(0, -0.45, 0) + "\nCHANNELS 3 Zrotation Xrotation Yrotation\n";
      t += "End Site\n{\nOFFSET " + v(0, -0.05, 0.1) + "\n}\n}\n}\n}\n";
    }
    t += "}\nMOTION\nFrames: 1\nFrame Time: 0.1\n0 " + std::to_string(0.95 * units_per_m) + " 0";
    for (int k = 0; k < 3 + 15 * 3; ++k) t += " 0";  // the hips' rotation, then 15 joints
    return t + "\n";
  };
  for (const auto& [units_per_m, unit] :
       std::vector<std::pair<double, std::string>>{{100.0, "cm"}, {1.0, "m"}, {1 / 0.0254, "inch"}}) {
    const std::string text = person(units_per_m);
    std::istringstream in(text);
    const Bvh b = read_bvh(in, "person.bvh", text.size());
    const BvhUnits got = bvh_units(b, find_bones(b, {}), 0);
    EXPECT_EQ(got.unit, unit);
    EXPECT_NEAR(got.scale * units_per_m, 1.0, 1e-12);
    EXPECT_NE(got.from.find("height"), std::string::npos) << got.from;
  }
  // a giant (50 m in metres): no unit makes it a person; the error says so
  const std::string giant = person(1.0);
  std::istringstream in(giant);
  const Bvh b = read_bvh(in, "giant.bvh", giant.size());
  BvhBones bones = find_bones(b, {});
  Bvh scaled = b;
  for (auto& j : scaled.joints) {
    j.offset *= 28.0;
    j.end_site *= 28.0;
  }
  scaled.frames[0][1] *= 28.0;
  EXPECT_THROW(bvh_units(scaled, bones, 0), std::runtime_error);
}

}  // namespace
}  // namespace ulna::io

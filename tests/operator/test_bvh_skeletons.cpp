// Motion capture from skeletons built like public sets' (docs/operators.md): a ground-projection
// root above the hips, a rest pose lying down and a first frame that is no rest pose, collar and
// twist bones between the chest and the elbow, 3ds Max Biped's spaced names. Each skeleton is
// built here with its motion, and the import is checked against that construction: the joints
// taken for each role, the units, and in every frame the spine, the upper arm's direction and
// the forearm's in the anatomical chest frame, and the arms' lengths.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <functional>
#include <map>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "io/bvh.hpp"
#include "ulna/operator.hpp"

namespace ulna::io {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

Eigen::Matrix3d rot(char a, double rad) { return Eigen::AngleAxisd(rad, Eigen::Vector3d::Unit(a - 'X')).toRotationMatrix(); }

/// A joint of a test skeleton: offsets in metres in the standing T-pose (Y up, facing +Z,
/// the person's left along +X).
struct TJoint {
  std::string name;
  int parent = -1;
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  bool end = false;
  Eigen::Vector3d end_site = Eigen::Vector3d::Zero();
  bool positions = false;  ///< position channels (the root; a pelvis under a ground root)
  char kind =
      's';  ///< how it moves: g ground root, p pelvis, s spine, n neck, c collar, u upper arm, t twist, f forearm, h hand, l leg, x fixed
};

/// How a set names and arranges its bones.
struct Style {
  std::string label;
  std::string ground;  ///< a ground-projection root's name ("": none)
  std::string pelvis;
  std::vector<std::string> spine;  ///< pelvis to chest, the last one the chest
  std::string neck, head;
  std::function<std::string(const std::string& part, int side)>
      name;                   ///< part: collar, upper, upper2, fore, fore2, hand, thigh, shin, foot, toe
  bool twist = false;         ///< upper2 and fore2: twist bones half-way down the upper arm and forearm
  bool collars = true;        ///< false: the upper arms hang from the chest (Kinect's)
  int legs_on = -1;           ///< the thighs hang from this spine bone (Biped's: its Spine), -1: the pelvis
  bool arms_on_neck = false;  ///< the collars hang from the neck (Biped)
  bool ik_bones = false;      ///< IK helper bones under the ground root (Unreal's)
  bool legs = true;
  double units_per_m = 100.0;
  Eigen::Matrix3d rest = Eigen::Matrix3d::Identity();  ///< Q: every bone's frame turned by it (a lying rest pose)
};

struct TSkeleton {
  std::vector<TJoint> joints;
  int add(const TJoint& j) {
    joints.push_back(j);
    return static_cast<int>(joints.size()) - 1;
  }
  int at(const std::string& n) const {
    for (std::size_t i = 0; i < joints.size(); ++i) {
      if (joints[i].name == n) return static_cast<int>(i);
    }
    ADD_FAILURE() << "no joint " << n;
    return 0;
  }
};

/// The test body: upper arm 0.29 m, forearm 0.24 m (split in two by a twist bone if the style
/// has them), collar 0.14 m, spine 0.42 m, legs 0.95 m.
TSkeleton build(const Style& st) {
  TSkeleton k;
  int parent = -1;
  if (!st.ground.empty()) parent = k.add({st.ground, -1, {0, 0, 0}, false, {}, true, 'g'});
  const int pelvis = k.add({st.pelvis, parent, {0, 0.95, 0}, false, {}, true, 'p'});
  const double seg = 0.42 / static_cast<double>(st.spine.size());
  int top = pelvis;
  std::vector<int> spine;
  for (const auto& s : st.spine) spine.push_back(top = k.add({s, top, {0, seg, 0}, false, {}, false, 's'}));
  const int neck = k.add({st.neck, top, {0, 0.08, 0}, false, {}, false, 'n'});
  k.add({st.head, neck, {0, 0.10, 0.02}, true, {0, 0.18, 0}, false, 'n'});
  for (int s = 0; s < 2; ++s) {
    const double x = s == 0 ? -1 : 1;
    const int collar = !st.collars ? top
                                   : k.add({st.name("collar", s),
                                            st.arms_on_neck ? neck : top,
                                            {x * 0.03, st.arms_on_neck ? -0.02 : 0.05, 0},
                                            false,
                                            {},
                                            false,
                                            'c'});
    const Eigen::Vector3d to_upper = st.collars ? Eigen::Vector3d(x * 0.14, 0, 0) : Eigen::Vector3d(x * 0.17, 0.05, 0);
    int j = k.add({st.name("upper", s), collar, to_upper, false, {}, false, 'u'});
    double upper = 0.29, fore = 0.24;
    if (st.twist) {
      j = k.add({st.name("upper2", s), j, {x * upper / 2, 0, 0}, false, {}, false, 't'});
      upper /= 2;
    }
    j = k.add({st.name("fore", s), j, {x * upper, 0, 0}, false, {}, false, 'f'});
    if (st.twist) {
      j = k.add({st.name("fore2", s), j, {x * fore / 2, 0, 0}, false, {}, false, 't'});
      fore /= 2;
    }
    k.add({st.name("hand", s), j, {x * fore, 0, 0}, true, {x * 0.08, 0, 0}, false, 'h'});
  }
  for (int s = 0; st.legs && s < 2; ++s) {
    const double x = s == 0 ? -1 : 1;
    int j = k.add({st.name("thigh", s),
                   st.legs_on < 0 ? pelvis : spine[st.legs_on],
                   {x * 0.09, st.legs_on < 0 ? -0.06 : -0.09, 0},
                   false,
                   {},
                   false,
                   'l'});
    j = k.add({st.name("shin", s), j, {0, -0.43, 0}, false, {}, false, 'l'});
    j = k.add({st.name("foot", s), j, {0, -0.42, 0}, false, {}, false, 'l'});
    k.add({st.name("toe", s), j, {0, -0.06, 0.12}, true, {0, 0, 0.05}, false, 'l'});
  }
  if (st.ik_bones) {  // Unreal's: on the floor under the root, beside the feet
    const int r = k.add({"ik_foot_root", 0, {0, 0, 0}, false, {}, false, 'x'});
    k.add({"ik_foot_r", r, {-0.1, 0.05, 0.1}, true, {0, 0, 0.1}, false, 'x'});
    k.add({"ik_foot_l", r, {0.1, 0.05, 0.1}, true, {0, 0, 0.1}, false, 'x'});
  }
  return k;
}

/// The motion, frame k of n: a dance. The ground root wanders on the floor and turns; the
/// pelvis moves up to 1.1 m away from it, bobs and crouches (frame 0 is crouched: no rest
/// pose), leans and turns a full circle; every other joint turns about all three axes.
struct TFrame {
  std::vector<Eigen::Matrix3d> L;  ///< local rotations
  std::vector<Eigen::Vector3d> t;  ///< translations of the joints with position channels [m]
};

TFrame motion(const TSkeleton& k, int f, int n) {
  const double u = static_cast<double>(f) / n, w = 2 * std::numbers::pi * u;
  TFrame fr;
  for (std::size_t j = 0; j < k.joints.size(); ++j) {
    const TJoint& J = k.joints[j];
    const double ph = 0.7 * static_cast<double>(j);
    auto wave = [&](double amp, double freq, double shift) { return amp * kDeg * std::sin(freq * w + ph + shift); };
    Eigen::Matrix3d L = Eigen::Matrix3d::Identity();
    Eigen::Vector3d t = J.offset;
    switch (J.kind) {
      case 'g':
        t = Eigen::Vector3d(0.8 * std::sin(w), 0, 0.5 * std::sin(2 * w));
        L = rot('Y', 0.6 * std::sin(w));
        break;
      case 'p':
        t = Eigen::Vector3d(1.1 * std::cos(w), 0.65 + 0.3 * (1 - std::cos(w)) / 2, 0.7 * std::sin(w));  // [m]
        L = rot('Y', w) * rot('X', wave(20, 3, 0)) * rot('Z', wave(15, 2, 1));
        break;
      case 's':
        L = rot('Z', wave(8, 2, 0)) * rot('X', wave(10, 3, 1)) * rot('Y', wave(12, 1, 2));
        break;
      case 'n':
        L = rot('Z', wave(10, 2, 0)) * rot('X', wave(15, 3, 1)) * rot('Y', wave(25, 1, 2));
        break;
      case 'c':
        L = rot('Z', wave(10, 2, 0)) * rot('Y', wave(10, 3, 1));
        break;
      case 'u':
        L = rot('Z', wave(50, 2, 0) - (J.offset.x() < 0 ? -40 : 40) * kDeg) * rot('X', wave(30, 3, 1)) * rot('Y', wave(40, 1, 2));
        break;
      case 't':
        L = rot('X', wave(30, 2, 0));
        break;
      case 'f':
        L = rot('Y', (J.offset.x() < 0 ? 1 : -1) * (50 * kDeg + wave(45, 3, 0))) * rot('X', wave(40, 2, 1));
        break;
      case 'h':
        L = rot('Z', wave(20, 2, 0)) * rot('Y', wave(20, 3, 1));
        break;
      case 'l':
        L = rot('X', wave(30, 2, 0) - 20 * kDeg) * rot('Z', wave(8, 3, 1));
        break;
      default:
        break;
    }
    fr.L.push_back(L);
    fr.t.push_back(t);
  }
  return fr;
}

/// Forward kinematics of the construction [m], the file's axes.
std::vector<Eigen::Vector3d> positions(const TSkeleton& k, const TFrame& fr) {
  std::vector<Eigen::Matrix3d> R(k.joints.size());
  std::vector<Eigen::Vector3d> p(k.joints.size());
  for (std::size_t j = 0; j < k.joints.size(); ++j) {
    const int par = k.joints[j].parent;
    R[j] = par < 0 ? fr.L[j] : Eigen::Matrix3d(R[par] * fr.L[j]);
    p[j] = par < 0 ? fr.t[j] : Eigen::Vector3d(p[par] + R[par] * fr.t[j]);
  }
  return p;
}

/// The BVH text, every bone's frame turned by st.rest (so its rest pose lies or stands as
/// that rotation says; the motion is the same): offsets and translations Q^T t, local
/// rotations Q^T L Q (the root's L Q), ZXY Euler angles.
std::string write(const TSkeleton& k, const Style& st, int n) {
  const Eigen::Matrix3d& Q = st.rest;
  std::ostringstream s;
  s.precision(17);
  auto vec = [&](const Eigen::Vector3d& v) {
    const Eigen::Vector3d w = st.units_per_m * (Q.transpose() * v);
    std::ostringstream o;
    o.precision(17);
    o << w.x() << " " << w.y() << " " << w.z();
    return o.str();
  };
  s << "HIERARCHY\n";
  std::vector<int> open;
  for (std::size_t j = 0; j < k.joints.size(); ++j) {
    const TJoint& J = k.joints[j];
    while (!open.empty() && open.back() != J.parent) {
      s << "}\n";
      open.pop_back();
    }
    s << (J.parent < 0 ? "ROOT " : "JOINT ") << (J.name == "(root)" ? "" : J.name) << "\n{\n  OFFSET "
      << (J.parent < 0 ? "0 0 0" : vec(J.offset)) << "\n  CHANNELS " << (J.positions ? "6 Xposition Yposition Zposition " : "3 ")
      << "Zrotation Xrotation Yrotation\n";
    if (J.end) s << "  End Site\n  {\n    OFFSET " << vec(J.end_site) << "\n  }\n";
    open.push_back(static_cast<int>(j));
  }
  for (; !open.empty(); open.pop_back()) s << "}\n";
  s << "MOTION\nFrames: " << n << "\nFrame Time: " << 1.0 / 30 << "\n";
  for (int f = 0; f < n; ++f) {
    const TFrame fr = motion(k, f, n);
    for (std::size_t j = 0; j < k.joints.size(); ++j) {
      const TJoint& J = k.joints[j];
      if (J.positions) {
        const Eigen::Vector3d t = J.parent < 0 ? Eigen::Vector3d(st.units_per_m * fr.t[j])
                                               : Eigen::Vector3d(st.units_per_m * (Q.transpose() * fr.t[j]));
        s << t.x() << " " << t.y() << " " << t.z() << " ";
      }
      const Eigen::Matrix3d L = J.parent < 0 ? Eigen::Matrix3d(fr.L[j] * Q) : Eigen::Matrix3d(Q.transpose() * fr.L[j] * Q);
      const Eigen::Vector3d e = L.eulerAngles(2, 0, 1) / kDeg;
      s << e.x() << " " << e.y() << " " << e.z() << (j + 1 < k.joints.size() ? " " : "\n");
    }
  }
  return s.str();
}

double angle(const Eigen::Vector3d& a, const Eigen::Vector3d& b) { return std::atan2(a.cross(b).norm(), a.dot(b)); }

std::map<std::string, std::string> roles(const BvhImport& imp) { return {imp.bones.matched.begin(), imp.bones.matched.end()}; }

struct Worst {
  double spine = 0, upper_arm = 0, forearm = 0, upper_len = 0, fore_len = 0;
};

/// Imports the style's clip and compares every frame with the construction: the spine's angle
/// from the vertical, the upper arm's and the forearm's directions in the anatomical chest
/// frame (up from the pelvis to the neck, left along the upper-arm joints), the lengths.
Worst check(const Style& st, const std::string& truth_pelvis, const BvhImportOptions& o, BvhImport* out = nullptr) {
  const int n = 90;
  const TSkeleton k = build(st);
  const std::string text = write(k, st, n);
  std::istringstream in(text);
  const Bvh b = read_bvh(in, st.label + ".bvh", text.size());
  const BvhImport imp = import_bvh(b, o);
  if (out) *out = imp;
  std::string matched;
  for (const auto& [role, bone] : imp.bones.matched) matched += role + "=" + bone + " ";
  testing::Test::RecordProperty(st.label + " roles", matched);
  testing::Test::RecordProperty(st.label + " units",
                                imp.units.unit + ": " + imp.units.from + "; up " + imp.up.name + " from " + imp.up.from);
  EXPECT_NEAR(imp.units.scale * st.units_per_m, 1.0, 1e-12) << st.label << ": " << imp.units.unit << " from " << imp.units.from;
  const double m = imp.units.scale * st.units_per_m;  // file metres to true metres (1 when the units are right)
  Worst w;
  const int pel = k.at(truth_pelvis), nk = k.at(st.neck);
  std::array<std::array<int, 3>, 2> arm;
  for (int s = 0; s < 2; ++s) arm[s] = {k.at(st.name("upper", s)), k.at(st.name("fore", s)), k.at(st.name("hand", s))};
  const OperatorEvent* torso = nullptr;
  for (const auto& e : imp.session.events) {
    const int f = static_cast<int>(std::lround(e.t * 30));
    const std::vector<Eigen::Vector3d> p = positions(k, motion(k, f, n));
    const Eigen::Vector3d up = (p[nk] - p[pel]).normalized();
    Eigen::Vector3d left = p[arm[1][0]] - p[arm[0][0]];
    left = (left - left.dot(up) * up).normalized();
    Eigen::Matrix3d C;
    C << left.cross(up), left, up;
    if (e.type == OperatorEvent::Type::kTorso) {
      torso = &e;
      w.spine =
          std::max(w.spine, std::abs(angle(e.torso.R.col(2), Eigen::Vector3d::UnitZ()) - angle(up, Eigen::Vector3d::UnitY())));
      continue;
    }
    const auto& a = imp.op.arms[e.side];
    const Eigen::Vector3d wrist = e.tracker.X_ST.p, elbow = e.tracker.X_ST.p + e.tracker.X_ST.R * a.p_TE;
    const Eigen::Vector3d shoulder = torso->torso.p + torso->torso.R * torso->shoulders_C[e.side];
    const Eigen::Matrix3d& R = torso->torso.R;
    const auto& J = arm[e.side];
    w.upper_arm = std::max(w.upper_arm, angle(R.transpose() * (elbow - shoulder), C.transpose() * (p[J[1]] - p[J[0]])));
    w.forearm = std::max(w.forearm, angle(R.transpose() * (wrist - elbow), C.transpose() * (p[J[2]] - p[J[1]])));
    w.upper_len = std::max(w.upper_len, std::abs(a.upper_arm / m - (p[J[1]] - p[J[0]]).norm()));
    w.fore_len = std::max(w.fore_len, std::abs(a.forearm() / m - (p[J[2]] - p[J[1]]).norm()));
  }
  return w;
}

void expect_exact(const Worst& w, const std::string& label) {
  testing::Test::RecordProperty(
      label, testing::PrintToString(std::vector<double>{w.spine, w.upper_arm, w.forearm, w.upper_len, w.fore_len}));
  EXPECT_LE(w.spine, 1e-9) << label << ": the spine's angle from the vertical [rad]";
  EXPECT_LE(w.upper_arm, 1e-9) << label << ": the upper arm's direction in the chest frame [rad]";
  EXPECT_LE(w.forearm, 1e-9) << label << ": the forearm's direction in the chest frame [rad]";
  EXPECT_LE(w.upper_len, 1e-9) << label << ": the upper arm's length [m]";
  EXPECT_LE(w.fore_len, 1e-9) << label << ": the forearm's length [m]";
}

std::function<std::string(const std::string&, int)> suffixed(std::map<std::string, std::string> parts, const std::string& r,
                                                             const std::string& l) {
  return [parts, r, l](const std::string& part, int side) { return parts.at(part) + (side == 0 ? r : l); };
}

/// Bandai-Namco-like names (Shoulder_R, UpperArm_R, LowerArm_R, Hand_R, UpperLeg_R) under a
/// ground root named `ground`, in cm.
Style ground_rooted(const std::string& ground) {
  Style st;
  st.label = "ground root " + ground;
  st.ground = ground;
  st.pelvis = "Hips";
  st.spine = {"Spine", "Chest"};
  st.neck = "Neck";
  st.head = "Head";
  st.name = suffixed({{"collar", "Shoulder"},
                      {"upper", "UpperArm"},
                      {"fore", "LowerArm"},
                      {"hand", "Hand"},
                      {"thigh", "UpperLeg"},
                      {"shin", "LowerLeg"},
                      {"foot", "Foot"},
                      {"toe", "Toes"}},
                     "_R", "_L");
  return st;
}

TEST(BvhSkeletons, AGroundProjectionRootIsNotThePelvis) {
  for (const std::string ground : {"Reference", "joint_Root", "root"}) {
    const Style st = ground_rooted(ground);
    BvhImportOptions given;  // the units given: the body frame alone
    given.scale = 0.01;
    BvhImport imp;
    expect_exact(check(st, "Hips", given, &imp), st.label + ", --scale given");
    expect_exact(check(st, "Hips", {}, &imp), st.label);  // and without any flag
    EXPECT_EQ(imp.up.name, "+y") << imp.up.from;
    auto r = roles(imp);
    EXPECT_EQ(r["root"], ground);
    EXPECT_EQ(r["pelvis"], "Hips");
    EXPECT_EQ(r["spine"], "Spine Chest");
    EXPECT_EQ(r["chest"], "Chest");
    EXPECT_EQ(r["neck"], "Neck");
    EXPECT_EQ(r["right_collar"], "Shoulder_R");
    EXPECT_EQ(r["right_shoulder"], "UpperArm_R");
    EXPECT_EQ(r["right_elbow"], "LowerArm_R");
    EXPECT_EQ(r["left_wrist"], "Hand_L");
  }
}

TEST(BvhSkeletons, TheUnitsComeFromBoneLengthsWhateverThePose) {
  // Unreal's names under a floor root named root, IK bones beside the feet, the rest pose
  // lying on its back (every bone's frame turned 90 deg about X), frame 0 crouched, in cm, m
  // and inches: the units from the legs' and the spine's bones
  Style st;
  st.ground = "root";
  st.pelvis = "pelvis";
  st.spine = {"spine_01", "spine_02", "spine_03"};
  st.neck = "neck_01";
  st.head = "head";
  st.name = suffixed({{"collar", "clavicle"},
                      {"upper", "upperarm"},
                      {"fore", "lowerarm"},
                      {"hand", "hand"},
                      {"thigh", "thigh"},
                      {"shin", "calf"},
                      {"foot", "foot"},
                      {"toe", "ball"}},
                     "_r", "_l");
  st.ik_bones = true;
  st.rest = rot('X', -90 * kDeg);
  for (const auto& [units_per_m, unit] :
       std::vector<std::pair<double, std::string>>{{100.0, "cm"}, {1.0, "m"}, {1 / 0.0254, "inch"}}) {
    st.units_per_m = units_per_m;
    st.label = "unreal names, lying rest pose, " + unit;
    BvhImport imp;
    expect_exact(check(st, "pelvis", {}, &imp), st.label);
    EXPECT_EQ(imp.units.unit, unit);
    EXPECT_NE(imp.units.from.find("bone lengths"), std::string::npos) << imp.units.from;
    EXPECT_NE(imp.units.from.find("legs"), std::string::npos) << imp.units.from;
    EXPECT_EQ(roles(imp)["pelvis"], "pelvis");
    EXPECT_EQ(roles(imp)["right_shoulder"], "upperarm_r");
  }
  // no legs, no head beyond the neck: the arms' span from the offsets
  st.legs = false;
  st.ik_bones = false;
  st.units_per_m = 1000.0;
  st.label = "no legs, mm";
  BvhImport imp;
  expect_exact(check(st, "pelvis", {}, &imp), st.label);
  EXPECT_EQ(imp.units.unit, "mm");
  EXPECT_NE(imp.units.from.find("arm"), std::string::npos) << imp.units.from;
}

TEST(BvhSkeletons, TheShoulderIsTheUpperArmJointNotTheCollarOrATwistBone) {
  // DAZ / Poser names with bend and twist bones half-way down the upper arm and the forearm
  Style daz;
  daz.label = "DAZ twist bones";
  daz.pelvis = "hip";
  daz.spine = {"abdomen", "chest"};
  daz.neck = "neck";
  daz.head = "head";
  daz.twist = true;
  daz.name = [](const std::string& part, int side) {
    static const std::map<std::string, std::string> m = {
        {"collar", "Collar"},      {"upper", "ShldrBend"}, {"upper2", "ShldrTwist"}, {"fore", "ForearmBend"},
        {"fore2", "ForearmTwist"}, {"hand", "Hand"},       {"thigh", "Thigh"},       {"shin", "Shin"},
        {"foot", "Foot"},          {"toe", "Toe"}};
    return (side == 0 ? "r" : "l") + m.at(part);
  };
  BvhImport imp;
  expect_exact(check(daz, "hip", {}, &imp), daz.label);
  auto r = roles(imp);
  EXPECT_EQ(r["pelvis"], "hip");
  EXPECT_EQ(r["right_collar"], "rCollar");
  EXPECT_EQ(r["right_shoulder"], "rShldrBend");
  EXPECT_EQ(r["right_elbow"], "rForearmBend");
  EXPECT_EQ(r["right_wrist"], "rHand");
  EXPECT_EQ(r["left_shoulder"], "lShldrBend");
  EXPECT_NEAR(imp.op.arms[0].upper_arm, 0.29, 1e-9);
  // 3ds Max Biped's names (spaces written as _: the side alone, "Bip01_R_UpperArm"), the
  // thighs under its Spine, the clavicles under its Neck, in inches: the legs and the spine
  // branch at Bip01_Spine
  Style biped;
  biped.label = "Biped";
  biped.pelvis = "Bip01";
  biped.spine = {"Bip01_Pelvis", "Bip01_Spine", "Bip01_Spine1"};
  biped.neck = "Bip01_Neck";
  biped.head = "Bip01_Head";
  biped.legs_on = 1;
  biped.arms_on_neck = true;
  biped.units_per_m = 1 / 0.0254;
  biped.name = [](const std::string& part, int side) {
    static const std::map<std::string, std::string> m = {{"collar", "Clavicle"}, {"upper", "UpperArm"}, {"fore", "Forearm"},
                                                         {"hand", "Hand"},       {"thigh", "Thigh"},    {"shin", "Calf"},
                                                         {"foot", "Foot"},       {"toe", "Toe0"}};
    return std::string("Bip01_") + (side == 0 ? "R_" : "L_") + m.at(part);
  };
  expect_exact(check(biped, "Bip01_Spine", {}, &imp), biped.label);
  r = roles(imp);
  EXPECT_EQ(r["pelvis"], "Bip01_Spine") << "where the legs and the spine branch";
  EXPECT_EQ(r["right_collar"], "Bip01_R_Clavicle");
  EXPECT_EQ(r["right_shoulder"], "Bip01_R_UpperArm");
  EXPECT_EQ(r["left_elbow"], "Bip01_L_Forearm");
  EXPECT_EQ(r["neck"], "Bip01_Neck");
}

TEST(BvhSkeletons, PublicSetsNamingAndShapesAreRecognised) {
  auto prefixed = [](const std::string& prefix, std::map<std::string, std::string> parts) {
    return
        [prefix, parts](const std::string& part, int side) { return prefix + (side == 0 ? "Right" : "Left") + parts.at(part); };
  };
  const std::map<std::string, std::string> hik = {{"collar", "Shoulder"}, {"upper", "Arm"},   {"fore", "ForeArm"},
                                                  {"hand", "Hand"},       {"thigh", "UpLeg"}, {"shin", "Leg"},
                                                  {"foot", "Foot"},       {"toe", "ToeBase"}};
  auto named = [](const std::string& label, const std::string& prefix, std::vector<std::string> spine) {
    Style st;
    st.label = label;
    st.pelvis = prefix + "Hips";
    for (auto& s : spine) s = prefix + s;
    st.spine = spine;
    st.neck = prefix + "Neck";
    st.head = prefix + "Head";
    return st;
  };
  std::vector<Style> sets;
  Style cmu = named("CMU", "", {"LowerBack", "Spine", "Spine1"});  // as converted to BVH: LHipJoint above the thigh, CMU units
  cmu.name = [](const std::string& part, int side) {
    static const std::map<std::string, std::string> m = {{"collar", "Shoulder"}, {"upper", "Arm"},  {"fore", "ForeArm"},
                                                         {"hand", "Hand"},       {"shin", "UpLeg"}, {"foot", "Leg"},
                                                         {"toe", "Foot"}};
    if (part == "thigh") return std::string(side == 0 ? "RHipJoint" : "LHipJoint");
    return (side == 0 ? "Right" : "Left") + m.at(part);
  };
  cmu.units_per_m = 1 / 0.056444;
  sets.push_back(cmu);
  Style mixamo = named("Mixamo", "mixamorig:", {"Spine", "Spine1", "Spine2"});  // in cm
  mixamo.name = prefixed("mixamorig:", hik);
  sets.push_back(mixamo);
  Style lafan =
      named("LAFAN1", "", {"Spine", "Spine1", "Spine2"});  // the bones' frames along X: the zero pose lies on its side; cm
  auto parts = hik;
  parts["toe"] = "Toe";
  lafan.name = prefixed("", parts);
  lafan.rest = rot('Z', 90 * kDeg) * rot('X', 90 * kDeg);
  sets.push_back(lafan);
  Style unnamed = named("unnamed ground root", "", {"Spine", "Spine1", "Spine2"});  // "ROOT {" on the floor, in m
  unnamed.ground = "(root)";
  unnamed.name = prefixed("", hik);
  unnamed.units_per_m = 1.0;
  sets.push_back(unnamed);
  Style xsens = named("Xsens MVN", "", {});  // Pelvis, L5, L3, T12, T8; RightUpperLeg; in cm
  xsens.pelvis = "Pelvis";
  xsens.spine = {"L5", "L3", "T12", "T8"};
  xsens.name = prefixed("", {{"collar", "Shoulder"},
                             {"upper", "UpperArm"},
                             {"fore", "ForeArm"},
                             {"hand", "Hand"},
                             {"thigh", "UpperLeg"},
                             {"shin", "LowerLeg"},
                             {"foot", "Foot"},
                             {"toe", "Toe"}});
  sets.push_back(xsens);
  Style kinect = named("Kinect", "", {});  // the side last, no collars, the hips as leg joints; in m
  kinect.pelvis = "SpineBase";
  kinect.spine = {"SpineMid", "SpineShoulder"};
  kinect.collars = false;
  kinect.name = [](const std::string& part, int side) {
    static const std::map<std::string, std::string> m = {{"upper", "Shoulder"}, {"fore", "Elbow"}, {"hand", "Wrist"},
                                                         {"thigh", "Hip"},      {"shin", "Knee"},  {"foot", "Ankle"},
                                                         {"toe", "Foot"}};
    return m.at(part) + (side == 0 ? "Right" : "Left");
  };
  kinect.units_per_m = 1.0;
  sets.push_back(kinect);
  Style motive = named("OptiTrack Motive", "Take001_", {"Ab", "Chest"});  // a numbered take prefix, LUArm, LFArm; in mm
  motive.pelvis = "Take001_Hip";
  motive.name = [](const std::string& part, int side) {
    static const std::map<std::string, std::string> m = {{"collar", "Shoulder"}, {"upper", "UArm"},  {"fore", "FArm"},
                                                         {"hand", "Hand"},       {"thigh", "Thigh"}, {"shin", "Shin"},
                                                         {"foot", "Foot"},       {"toe", "Toe"}};
    return std::string("Take001_") + (side == 0 ? "R" : "L") + m.at(part);
  };
  motive.units_per_m = 1000.0;
  sets.push_back(motive);
  for (const Style& st : sets) {
    BvhImport imp;
    expect_exact(check(st, st.pelvis, {}, &imp), st.label);
    auto r = roles(imp);
    EXPECT_EQ(r["pelvis"], st.pelvis) << st.label;
    EXPECT_EQ(r["chest"], st.spine.back()) << st.label;
    EXPECT_EQ(r["neck"], st.neck) << st.label;
    EXPECT_EQ(r["head"], st.head) << st.label;
    for (int s = 0; s < 2; ++s) {
      const std::string side = s == 0 ? "right" : "left";
      if (st.collars) {
        EXPECT_EQ(r[side + "_collar"], st.name("collar", s)) << st.label;
      } else {
        EXPECT_EQ(r.count(side + "_collar"), 0u) << st.label;
      }
      EXPECT_EQ(r[side + "_shoulder"], st.name("upper", s)) << st.label;
      EXPECT_EQ(r[side + "_elbow"], st.name("fore", s)) << st.label;
      EXPECT_EQ(r[side + "_wrist"], st.name("hand", s)) << st.label;
    }
    EXPECT_EQ(r.count("root"), st.ground.empty() ? 0u : 1u) << st.label;
    EXPECT_EQ(imp.up.name, "+y") << st.label;
  }
}

}  // namespace
}  // namespace ulna::io

#include "sim/arm_chain_mujoco.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>

namespace ulna::sim {
namespace {

using Vec3 = Eigen::Vector3d;

std::string lower(std::string s) {
  for (char& ch : s) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return s;
}

/// A joint name's words: split at separators and where lower case turns to upper
/// ("RElbowRoll" -> r, elbow, roll; "right_elbow_joint" -> right, elbow, joint).
std::vector<std::string> words(const std::string& name) {
  std::vector<std::string> out;
  std::string w;
  for (std::size_t i = 0; i < name.size(); ++i) {
    const char ch = name[i];
    if (!std::isalnum(static_cast<unsigned char>(ch))) {
      if (!w.empty()) out.push_back(lower(w));
      w.clear();
      continue;
    }
    const bool upper = std::isupper(static_cast<unsigned char>(ch)) != 0;
    const bool prev_lower = i > 0 && std::islower(static_cast<unsigned char>(name[i - 1]));
    const bool next_lower = i + 1 < name.size() && std::islower(static_cast<unsigned char>(name[i + 1]));
    const bool prev_upper = i > 0 && std::isupper(static_cast<unsigned char>(name[i - 1]));
    if (upper && !w.empty() && (prev_lower || (prev_upper && next_lower))) {
      out.push_back(lower(w));
      w.clear();
    }
    w += ch;
  }
  if (!w.empty()) out.push_back(lower(w));
  return out;
}

/// 0 right, 1 left, -1 neither, from a name's words.
int side_of(const std::string& name) {
  static const char* kParts[] = {"shoulder", "elbow", "wrist", "arm", "forearm", "hand", "upper"};
  for (const std::string& w : words(name)) {
    if (w == "right" || w == "r") return 0;
    if (w == "left" || w == "l") return 1;
    if (w.rfind("right", 0) == 0) return 0;
    if (w.rfind("left", 0) == 0) return 1;
    for (const char* part : kParts) {  // rshoulder, lelbow
      if (w.size() > 1 && w.substr(1) == part) return w[0] == 'r' ? 0 : w[0] == 'l' ? 1 : -1;
    }
  }
  return -1;
}

bool has_word_part(const std::string& name, const char* part) { return lower(name).find(part) != std::string::npos; }

std::string body_name(const mjModel* m, int b) {
  const char* n = mj_id2name(m, mjOBJ_BODY, b);
  return n ? n : "body" + std::to_string(b);
}

/// Bodies from the world down to b (world excluded).
std::vector<int> path_to(const mjModel* m, int b) {
  std::vector<int> path;
  for (int k = b; k > 0; k = m->body_parentid[k]) path.push_back(k);
  std::reverse(path.begin(), path.end());
  return path;
}

/// The hinge joints of body b, in order.
std::vector<int> hinges_of(const mjModel* m, int b) {
  std::vector<int> out;
  for (int j = m->body_jntadr[b]; j >= 0 && j < m->body_jntadr[b] + m->body_jntnum[b]; ++j) {
    if (m->jnt_type[j] == mjJNT_HINGE) out.push_back(j);
  }
  return out;
}

bool subtree_has_hinge(const mjModel* m, int b) {
  for (int k = b; k < m->nbody; ++k) {
    bool inside = false;
    for (int a = k; a > 0; a = m->body_parentid[a]) inside = inside || a == b;
    if (inside && !hinges_of(m, k).empty()) return true;
  }
  return false;
}

/// The elbow of a side: the hinge joints of that side named like an elbow; of several
/// (RElbowYaw, RElbowRoll), the last not named roll/yaw/twist, else the last.
/// The anchor of the nearest hinge joint up the tree from joint j's body (the same body's
/// earlier joints first) that lies more than 3 cm from j's anchor; j's own anchor if none.
Vec3 joint_above(const mjModel* m, const mjData* d, int j) {
  const Vec3 a(d->xanchor[3 * j], d->xanchor[3 * j + 1], d->xanchor[3 * j + 2]);
  for (int b = m->jnt_bodyid[j]; b > 0; b = m->body_parentid[b]) {
    for (int k = m->body_jntadr[b] + m->body_jntnum[b] - 1; k >= m->body_jntadr[b]; --k) {
      if ((b == m->jnt_bodyid[j] && k >= j) || m->jnt_type[k] != mjJNT_HINGE) continue;
      const Vec3 p(d->xanchor[3 * k], d->xanchor[3 * k + 1], d->xanchor[3 * k + 2]);
      if ((p - a).norm() > 0.03) return p;
    }
  }
  return a;
}

int find_elbow(const mjModel* m, const mjData* d, int s) {
  std::vector<int> elbows;
  for (int j = 0; j < m->njnt; ++j) {
    const std::string n = joint_name(m, j);
    if (m->jnt_type[j] == mjJNT_HINGE && has_word_part(n, "elbow") && side_of(n) == s) elbows.push_back(j);
  }
  if (elbows.empty()) return -1;
  if (elbows.size() > 1) {
    // several joints named for the elbow (Booster T1's Elbow_Pitch and Elbow_Yaw, NAO's ElbowYaw and
    // ElbowRoll): the elbow bends, so its axis runs across the upper arm; one along the upper arm
    // (the link up to it from the joint above) turns the upper arm instead. The deepest that bends.
    for (auto it = elbows.rbegin(); it != elbows.rend(); ++it) {
      const Vec3 a(d->xanchor[3 * *it], d->xanchor[3 * *it + 1], d->xanchor[3 * *it + 2]);
      const Vec3 up = joint_above(m, d, *it) - a;
      const Vec3 axis = Vec3(d->xaxis[3 * *it], d->xaxis[3 * *it + 1], d->xaxis[3 * *it + 2]).normalized();
      if (up.norm() > 0.03 && std::abs(axis.dot(up.normalized())) < std::cos(45.0 * M_PI / 180.0)) return *it;
    }
  }
  for (auto it = elbows.rbegin(); it != elbows.rend(); ++it) {
    const std::string n = lower(joint_name(m, *it));
    if (n.find("roll") == std::string::npos && n.find("yaw") == std::string::npos && n.find("twist") == std::string::npos) {
      return *it;
    }
  }
  return elbows.back();
}

int require_joint(const mjModel* m, const std::string& name, const char* side) {
  const int j = mj_name2id(m, mjOBJ_JOINT, name.c_str());
  if (j < 0) throw ChainSpecError(std::string("--chain ") + side + ": the model has no joint \"" + name + "\"");
  if (m->jnt_type[j] != mjJNT_HINGE)
    throw ChainSpecError(std::string("--chain ") + side + ": joint \"" + name + "\" is not a hinge");
  return j;
}

bool descends_from(const mjModel* m, int b, int ancestor) {
  for (int k = b; k >= 0; k = k == 0 ? -1 : m->body_parentid[k]) {
    if (k == ancestor) return true;
  }
  return false;
}

/// A given chain is one path down the model's tree, torso to forearm: no joint twice, each
/// joint after the one before it (in a body below it, or later in the same body).
void check_given_chain(const mjModel* m, const std::vector<int>& chain, const char* side) {
  const std::string what = std::string("--chain ") + side + ": ";
  for (std::size_t i = 0; i < chain.size(); ++i) {
    for (std::size_t k = 0; k < i; ++k) {
      if (chain[k] == chain[i]) {
        throw ChainSpecError(what + "joint \"" + joint_name(m, chain[i]) + "\" is named twice (positions " +
                             std::to_string(k + 1) + " and " + std::to_string(i + 1) + "); a chain names each joint once");
      }
    }
  }
  for (std::size_t i = 1; i < chain.size(); ++i) {
    const int a = chain[i - 1], b = chain[i];
    const bool same_body = m->jnt_bodyid[a] == m->jnt_bodyid[b];
    if (!descends_from(m, m->jnt_bodyid[b], m->jnt_bodyid[a]) || (same_body && b < a)) {
      throw ChainSpecError(what + "joint \"" + joint_name(m, b) + "\" does not come after \"" + joint_name(m, a) +
                           "\" on one path down the model's tree (the chain's joints go torso to forearm, in order)");
    }
  }
}

/// The hinge joints after joint `from` down the arm: the rest of its body, then the one child
/// body with joints below it, until the hand branches into fingers.
std::vector<int> joints_after(const mjModel* m, int from) {
  std::vector<int> out;
  int b = m->jnt_bodyid[from];
  for (int j : hinges_of(m, b)) {
    if (j > from) out.push_back(j);
  }
  for (;;) {
    std::vector<int> kids;
    for (int k = b + 1; k < m->nbody; ++k) {
      if (m->body_parentid[k] == b && subtree_has_hinge(m, k)) kids.push_back(k);
    }
    if (kids.size() != 1) break;
    b = kids[0];
    for (int j : hinges_of(m, b)) out.push_back(j);
  }
  return out;
}

ChainJoint chain_joint(const mjModel* m, const mjData* d, int j) {
  ChainJoint cj;
  cj.name = joint_name(m, j);
  cj.id = j;
  cj.axis = Vec3(d->xaxis[3 * j], d->xaxis[3 * j + 1], d->xaxis[3 * j + 2]).normalized();
  cj.point = Vec3(d->xanchor[3 * j], d->xanchor[3 * j + 1], d->xanchor[3 * j + 2]);
  cj.q0 = m->qpos0[m->jnt_qposadr[j]];
  if (m->jnt_limited[j]) {
    cj.lower = m->jnt_range[2 * j];
    cj.upper = m->jnt_range[2 * j + 1];
  }
  return cj;
}

Vec3 body_pos(const mjData* d, int b) { return {d->xpos[3 * b], d->xpos[3 * b + 1], d->xpos[3 * b + 2]}; }

Pose frame_of(const mjModel* m, const mjData* d, int body, int site) {
  Pose X;
  const mjtNum* R = site >= 0 ? d->site_xmat + 9 * site : d->xmat + 9 * body;
  const mjtNum* p = site >= 0 ? d->site_xpos + 3 * site : d->xpos + 3 * body;
  for (int r = 0; r < 3; ++r) {
    X.p[r] = p[r];
    for (int c = 0; c < 3; ++c) X.R(r, c) = R[3 * r + c];
  }
  (void)m;
  return X;
}

/// Where the forearm after elbow joint `je` ends, at qpos0: the first of a `{side}_tracker`
/// site below the elbow, the anchors of the joints after it, the bodies below it and their
/// centres of mass that lies more than 1 cm from the elbow's anchor; the anchor itself if none.
Vec3 forearm_end(const mjModel* m, const mjData* d, int je, const std::vector<int>& after, const std::string& site_name) {
  const Vec3 e(d->xanchor[3 * je], d->xanchor[3 * je + 1], d->xanchor[3 * je + 2]);
  const int eb = m->jnt_bodyid[je];
  std::vector<Vec3> ends;
  const int site = mj_name2id(m, mjOBJ_SITE, site_name.c_str());
  if (site >= 0 && descends_from(m, m->site_bodyid[site], eb))
    ends.emplace_back(d->site_xpos[3 * site], d->site_xpos[3 * site + 1], d->site_xpos[3 * site + 2]);
  for (int j : after) ends.emplace_back(d->xanchor[3 * j], d->xanchor[3 * j + 1], d->xanchor[3 * j + 2]);
  for (int k = eb + 1; k < m->nbody; ++k) {
    if (descends_from(m, k, eb)) ends.push_back(body_pos(d, k));
  }
  for (int k = eb; k < m->nbody; ++k) {
    if (descends_from(m, k, eb)) ends.emplace_back(d->xipos[3 * k], d->xipos[3 * k + 1], d->xipos[3 * k + 2]);
  }
  for (const auto& p : ends) {
    if ((p - e).norm() > 0.01) return p;
  }
  return e;
}

/// True when joint jr's axis runs along the forearm (within 30 degrees).
bool is_forearm_roll(const mjData* d, int je, int jr, const Vec3& end) {
  const Vec3 e(d->xanchor[3 * je], d->xanchor[3 * je + 1], d->xanchor[3 * je + 2]);
  const Vec3 axis(d->xaxis[3 * jr], d->xaxis[3 * jr + 1], d->xaxis[3 * jr + 2]);
  const Vec3 toward = end - e;
  return toward.norm() > 0 && std::abs(axis.normalized().dot(toward.normalized())) > std::cos(30.0 * M_PI / 180.0);
}

struct DataDeleter {
  void operator()(mjData* d) const noexcept { mj_deleteData(d); }
};

/// An arm's joint ids, torso to the tracker body, and the elbow's place among them.
struct JointChain {
  std::vector<int> joints;
  int elbow = -1;
};

/// The chain named by --chain (side name sn): the elbow is the joint named for one, else the
/// fourth (or the last of a shorter chain).
JointChain given_chain(const mjModel* m, const ChainSpec& spec, const char* sn) {
  JointChain c;
  for (const auto& n : spec.joints) c.joints.push_back(require_joint(m, n, sn));
  check_given_chain(m, c.joints, sn);
  for (std::size_t i = 0; i < c.joints.size(); ++i) {
    if (has_word_part(joint_name(m, c.joints[i]), "elbow")) c.elbow = static_cast<int>(i);
  }
  if (c.elbow < 0) c.elbow = c.joints.size() >= 4 ? 3 : static_cast<int>(c.joints.size()) - 1;
  return c;
}

/// The hinges from where the arms part (below the lowest body the other elbow shares) to the
/// elbow je of side s; for a model with one arm, from its first shoulder joint named for its
/// side, else every joint above the elbow.
std::vector<int> joints_to_elbow(const mjModel* m, const mjData* d, int s, int je) {
  std::vector<int> chain;
  const int other = find_elbow(m, d, 1 - s);
  const std::vector<int> path = path_to(m, m->jnt_bodyid[je]);
  std::size_t first = 0;
  if (other >= 0) {
    const std::vector<int> op = path_to(m, m->jnt_bodyid[other]);
    while (first < path.size() && first < op.size() && path[first] == op[first]) ++first;
  }
  for (std::size_t i = first; i < path.size(); ++i) {
    for (int j : hinges_of(m, path[i])) {
      if (path[i] == m->jnt_bodyid[je] && j > je) break;
      chain.push_back(j);
    }
  }
  if (other < 0 &&
      chain.size() > 1) {  // one arm: from its first shoulder joint named for its side, else every joint above the elbow
    std::size_t k = 0;
    while (k + 1 < chain.size() && side_of(joint_name(m, chain[k])) != s) ++k;
    if (k + 1 < chain.size()) chain.erase(chain.begin(), chain.begin() + static_cast<long>(k));
  }
  return chain;
}

/// The chain found by joint names: the joints to side s's elbow, then the forearm roll if the
/// next joint's axis runs along the forearm (within 30 deg).
JointChain found_chain(const mjModel* m, const mjData* d, int s, const char* sn) {
  const int je = find_elbow(m, d, s);
  if (je < 0) {
    throw std::runtime_error(std::string("the model has no ") + sn + " elbow: looked for a hinge joint of that side named like " +
                             (s == 0 ? "right_elbow, r_elbow_joint, RElbowRoll" : "left_elbow, l_elbow_joint, LElbowRoll") +
                             "; name the chain with --chain " + sn + "=J1,J2,...");
  }
  JointChain c;
  c.joints = joints_to_elbow(m, d, s, je);
  c.elbow = static_cast<int>(c.joints.size()) - 1;
  const std::vector<int> after = joints_after(m, je);
  if (!after.empty() && is_forearm_roll(d, je, after[0], forearm_end(m, d, je, after, std::string(sn) + "_tracker"))) {
    c.joints.push_back(after[0]);
  }
  return c;
}

/// The tracker body: the chain's last joint's body, or the one named by --tracker-body.
int tracker_body_of(const mjModel* m, const ChainSpec& spec, const std::vector<int>& chain, const char* sn) {
  int tracker_body = m->jnt_bodyid[chain.back()];
  if (!spec.tracker_body.empty()) {
    tracker_body = mj_name2id(m, mjOBJ_BODY, spec.tracker_body.c_str());
    if (tracker_body < 0)
      throw ChainSpecError(std::string("--tracker-body ") + sn + ": the model has no body \"" + spec.tracker_body + "\"");
    if (!descends_from(m, tracker_body, m->jnt_bodyid[chain.back()])) {
      throw ChainSpecError(std::string("--tracker-body ") + sn + ": \"" + spec.tracker_body + "\" is not below joint \"" +
                           joint_name(m, chain.back()) + "\"");
    }
  }
  return tracker_body;
}

/// The tracker frame on tracker_body: its `{side}_tracker` site if the body carries it, else the body's.
void place_tracker(const mjModel* m, const mjData* d, int tracker_body, const std::string& site_name, ArmChain& c) {
  c.tracker_body = body_name(m, tracker_body);
  c.tracker_body_id = tracker_body;
  int site = mj_name2id(m, mjOBJ_SITE, site_name.c_str());
  if (site >= 0 && m->site_bodyid[site] != tracker_body) site = -1;  // a tracker site elsewhere is not this frame
  if (site >= 0) c.tracker_site = site_name;
  c.tracker_site_id = site;
  c.X_WT0 = frame_of(m, d, tracker_body, site);
}

}  // namespace

ArmChain read_arm_chain(const mjModel* m, Side side, const ChainSpec& spec) {
  const int s = side == Side::kRight ? 0 : 1;
  const char* sn = s == 0 ? "right" : "left";
  std::unique_ptr<mjData, DataDeleter> d(mj_makeData(m));
  mju_copy(d->qpos, m->qpos0, m->nq);
  mj_kinematics(m, d.get());

  const JointChain found = spec.joints.empty() ? found_chain(m, d.get(), s, sn) : given_chain(m, spec, sn);
  const std::vector<int>& chain = found.joints;  // joint ids, torso to the tracker body
  const int elbow = found.elbow;
  if (static_cast<int>(chain.size()) > kMaxChainJoints) {
    throw std::runtime_error(std::string("the ") + sn + " arm has " + std::to_string(chain.size()) +
                             " joints to the forearm; at most " + std::to_string(kMaxChainJoints));
  }
  const int tracker_body = tracker_body_of(m, spec, chain, sn);
  ArmChain c;
  c.side = side;
  for (int j : chain) c.joints.push_back(chain_joint(m, d.get(), j));
  c.elbow = elbow;
  const int je = chain[static_cast<std::size_t>(elbow)];
  const std::string site_name = std::string(sn) + "_tracker";
  std::vector<int> after(chain.begin() + elbow + 1, chain.end());
  for (int j : joints_after(m, chain.back())) after.push_back(j);
  const Vec3 wrist = forearm_end(m, d.get(), je, after, site_name);
  // the joint after the elbow is the forearm roll when its axis runs along the forearm; a
  // given chain may name another joint there (then no joint rolls the forearm: class general)
  if (static_cast<int>(chain.size()) > elbow + 1 &&
      is_forearm_roll(d.get(), je, chain[static_cast<std::size_t>(elbow) + 1], wrist)) {
    c.roll = elbow + 1;
  }
  for (int j : joints_after(m, chain.back())) c.wrist.push_back(chain_joint(m, d.get(), j));
  place_tracker(m, d.get(), tracker_body, site_name, c);
  try {
    c.classify(wrist);
  } catch (const std::invalid_argument& ex) {
    if (!spec.joints.empty()) throw ChainSpecError(std::string("--chain ") + sn + ": " + ex.what());
    throw std::runtime_error(std::string("the model's ") + ex.what());
  }
  return c;
}

std::array<ArmChain, 2> read_arm_chains(const mjModel* m, const std::array<ChainSpec, 2>& specs) {
  return {read_arm_chain(m, Side::kRight, specs[0]), read_arm_chain(m, Side::kLeft, specs[1])};
}

void parse_chain_option(const std::string& text, std::array<ChainSpec, 2>& specs, bool tracker_body) {
  const auto eq = text.find('=');
  const std::string what = tracker_body ? "--tracker-body" : "--chain";
  if (eq == std::string::npos) throw ChainSpecError(what + " " + text + ": expected right=... or left=...");
  const std::string side = text.substr(0, eq), rest = text.substr(eq + 1);
  if (side != "right" && side != "left") throw ChainSpecError(what + " " + text + ": the side is right or left");
  ChainSpec& s = specs[side == "right" ? 0 : 1];
  if (tracker_body) {
    if (rest.empty()) throw ChainSpecError(what + " " + text + ": no body");
    if (!s.tracker_body.empty()) throw ChainSpecError(what + " " + text + ": the " + side + " side is given twice");
    s.tracker_body = rest;
    return;
  }
  if (!s.joints.empty()) throw ChainSpecError(what + " " + text + ": the " + side + " side is given twice");
  std::size_t p = 0;
  while (p <= rest.size()) {
    const auto q = std::min(rest.find(',', p), rest.size());
    if (q > p) s.joints.push_back(rest.substr(p, q - p));
    p = q + 1;
  }
  if (s.joints.empty()) throw ChainSpecError(what + " " + text + ": no joints");
  for (std::size_t i = 0; i < s.joints.size(); ++i) {
    for (std::size_t k = 0; k < i; ++k) {
      if (s.joints[k] == s.joints[i]) {
        throw ChainSpecError(what + " " + text + ": joint \"" + s.joints[i] + "\" is named twice; a chain names each joint once");
      }
    }
  }
}

MujocoChainPose mujoco_chain_pose(const mjModel* m, mjData* d, const ArmChain& c, const ChainAngles& q) {
  mju_copy(d->qpos, m->qpos0, m->nq);
  for (int i = 0; i < c.size(); ++i) {
    const int j = c.joints[static_cast<std::size_t>(i)].id;
    if (j < 0 || j >= m->njnt)
      throw std::runtime_error("joint " + c.joints[static_cast<std::size_t>(i)].name + " is not this model's");
    d->qpos[m->jnt_qposadr[j]] = q[i];
  }
  mj_kinematics(m, d);
  const int body = c.tracker_body_id, site = c.tracker_site_id;
  if (body < 0 || body >= m->nbody || site >= m->nsite)
    throw std::runtime_error("the tracker body " + c.tracker_body + " is not this model's");
  MujocoChainPose out;
  out.X_WT = frame_of(m, d, body, site);
  out.p_WE = out.X_WT.R * c.p_TE + out.X_WT.p;
  return out;
}

double mujoco_chain_miss(const mjModel* m, mjData* d, const ArmChain& c, const ChainAngles& q, const Pose& X_WT) {
  const MujocoChainPose X = mujoco_chain_pose(m, d, c, q);
  const Vec3 elbow_asked = X_WT.R * c.p_TE + X_WT.p;
  const double elbow = (X.p_WE - elbow_asked).norm();
  const Vec3 f_asked = X_WT.R * c.f_T, f_reached = X.X_WT.R * c.f_T;
  const double direction = std::atan2(f_asked.cross(f_reached).norm(), f_asked.dot(f_reached));
  double orientation = 0.0;
  if (c.size() > c.elbow + 1) orientation = Eigen::AngleAxisd(Eigen::Matrix3d(X_WT.R.transpose() * X.X_WT.R)).angle();
  const double worst = std::max({elbow, direction, orientation});
  return std::isfinite(worst) ? worst : std::numeric_limits<double>::infinity();
}

namespace {

ArmModel chain_arm_model(const mjModel* m, Side side, const ChainSpec& spec) {
  ArmModel a;
  a.side = side;
  a.chain = read_arm_chain(m, side, spec);
  const ArmChain& c = *a.chain;
  DataPtr d(mj_makeData(m));
  mj_kinematics(m, d.get());
  const int root = robot_root_body(m);
  Eigen::Matrix3d R_WB;
  for (int r = 0; r < 3; ++r) {
    for (int k = 0; k < 3; ++k) R_WB(r, k) = d->xmat[9 * root + 3 * r + k];
  }
  const Vec3 p_WB = body_pos(d.get(), root);
  try {
    a.seed = seed_map(c, R_WB);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(std::string("the model's ") + e.what());
  }
  a.params = a.seed.params;
  a.p_BS_B = R_WB.transpose() * (c.p_WC0 - p_WB);
  for (int k = 0; k < kTrackedDof; ++k) {
    a.joint_ids[k] = a.seed.slot[k] >= 0 ? c.joints[static_cast<std::size_t>(a.seed.slot[k])].id : -1;
  }
  a.joint_ids[kWristPitch] = !c.wrist.empty() ? c.wrist[0].id : -1;
  a.wrist_yaw_id = c.wrist.size() >= 2 ? c.wrist[1].id : -1;
  a.upper_arm_body = m->jnt_bodyid[c.joints.front().id];
  a.forearm_body = c.tracker_body_id;
  a.hand_body = a.joint_ids[kWristPitch] >= 0 ? m->jnt_bodyid[a.joint_ids[kWristPitch]] : -1;
  return a;
}

}  // namespace

std::array<ArmModel, 2> robot_arm_models(const mjModel* m, const std::array<ChainSpec, 2>& specs) {
  const bool given =
      !specs[0].joints.empty() || !specs[1].joints.empty() || !specs[0].tracker_body.empty() || !specs[1].tracker_body.empty();
  std::string seed_why;
  if (!given) {
    try {
      return {arm_model(m, Side::kRight), arm_model(m, Side::kLeft)};
    } catch (const std::runtime_error& e) {
      seed_why = e.what();
    }
  }
  try {
    return {chain_arm_model(m, Side::kRight, specs[0]), chain_arm_model(m, Side::kLeft, specs[1])};
  } catch (const std::runtime_error& e) {
    if (seed_why.empty()) throw;
    throw std::runtime_error(std::string(e.what()) + " (and not the seed's arm: " + seed_why + ")");
  }
}

}  // namespace ulna::sim

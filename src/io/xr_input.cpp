// ulna — the operator's headset as the operator unit: xr_input.hpp.
#include "io/xr_input.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "io/json_input.hpp"

namespace ulna::io {
namespace {

using nlohmann::json;

constexpr double kMaxPosition = 100.0;  // [m] a room, not a stadium
constexpr double kMaxWristBend = 0.7;   // [rad] 40°: a wrist's flexion and deviation together, at most

bool finite_number(const json& v, double& out) {
  if (!v.is_number()) return false;
  out = v.get<double>();
  return std::isfinite(out);
}

/// A position coordinate within the room [m].
bool in_room(double x) { return std::abs(x) <= kMaxPosition; }

/// The quaternion (x, y, z, w) at v, normalised into `q`, where its norm (`norm`) is a rotation's:
/// 0.5 to 2.
bool rotation_of(const double* v, Eigen::Quaterniond& q, double& norm) {
  q = Eigen::Quaterniond(v[3], v[0], v[1], v[2]);  // Eigen: (w, x, y, z)
  norm = q.norm();
  if (!(norm >= 0.5 && norm <= 2.0)) return false;
  q.normalize();
  return true;
}

/// {"p": [x,y,z], "q": [x,y,z,w]} into `out`; false with `error` naming `what`.
bool read_pose(const json& j, const char* what, XrPose& out, std::string* error) {
  auto fail = [&](const std::string& why) {
    if (error) *error = std::string(what) + ": " + why;
    return false;
  };
  if (!j.is_object()) return fail("not an object {\"p\": [x, y, z], \"q\": [x, y, z, w]}");
  const auto p = j.find("p");
  const auto q = j.find("q");
  if (p == j.end() || !p->is_array() || p->size() != 3) return fail("\"p\" must be [x, y, z] in metres");
  if (q == j.end() || !q->is_array() || q->size() != 4) return fail("\"q\" must be [x, y, z, w]");
  double v[7];
  for (int k = 0; k < 3; ++k) {
    if (!finite_number((*p)[static_cast<std::size_t>(k)], v[k])) return fail("\"p\" has a non-number or non-finite value");
    if (!in_room(v[k])) return fail("\"p\" is more than 100 m from the reference space's origin");
  }
  for (int k = 0; k < 4; ++k) {
    if (!finite_number((*q)[static_cast<std::size_t>(k)], v[3 + k])) return fail("\"q\" has a non-number or non-finite value");
  }
  Eigen::Quaterniond quat;
  double n = 0.0;
  if (!rotation_of(v + 3, quat, n)) return fail("\"q\" is not a rotation (its norm is " + std::to_string(n) + ")");
  out.p = Eigen::Vector3d(v[0], v[1], v[2]);
  out.q = quat;
  return true;
}

/// A tracked hand: 25 joints of 7 numbers (x, y, z, qx, qy, qz, qw) in one flat array.
bool read_hand(const json& j, const char* what, hand::XrHandPoses& out, std::string* error) {
  auto fail = [&](const std::string& why) {
    if (error) *error = std::string("hands.") + what + ": " + why;
    return false;
  };
  constexpr std::size_t n = 7 * hand::kXrHandJoints;
  if (!j.is_array() || j.size() != n)
    return fail("must be 175 numbers: 25 joints' x, y, z, qx, qy, qz, qw in WebXR's joint order");
  for (std::size_t k = 0; k < static_cast<std::size_t>(hand::kXrHandJoints); ++k) {
    double v[7];
    for (std::size_t c = 0; c < 7; ++c) {
      if (!finite_number(j[7 * k + c], v[c]))
        return fail(std::string("joint ") + hand::kXrHandJointNames[k] + " has a non-number or non-finite value");
    }
    for (int c = 0; c < 3; ++c) {
      if (!in_room(v[c])) return fail(std::string("joint ") + hand::kXrHandJointNames[k] + " is more than 100 m from the origin");
    }
    Eigen::Quaterniond q;
    double norm = 0.0;
    if (!rotation_of(v + 3, q, norm))
      return fail(std::string("joint ") + hand::kXrHandJointNames[k] + "'s orientation is not a rotation");
    out[k].p = Eigen::Vector3d(v[0], v[1], v[2]);
    out[k].R = q.toRotationMatrix();
  }
  return true;
}

/// WebXR axes to ulna's: x_W = −z_X, y_W = −x_X, z_W = y_X.
Eigen::Matrix3d R_WX() {
  Eigen::Matrix3d R;
  R << 0, 0, -1,  //
      -1, 0, 0,   //
      0, 1, 0;
  return R;
}

Eigen::Matrix3d rot_z(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix(); }

/// A lower-case word of at most kXrPoseNameLimit characters (a pose's or a page's name).
bool is_word(const json& v) {
  if (!v.is_string()) return false;
  const auto& s = v.get_ref<const std::string&>();
  return !s.empty() && s.size() <= kXrPoseNameLimit &&
         std::all_of(s.begin(), s.end(), [](char c) { return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_'; });
}

/// The optional booleans and names of a frame, and a command ("" when all are good, else what is wrong).
std::string read_flags(const json& j, XrFrame& f) {
  for (auto [key, out] : {std::pair<const char*, bool*>{"calibrate", &f.calibrate}, {"clutch", &f.clutch}, {"stop", &f.stop}}) {
    const auto v = j.find(key);
    if (v == j.end()) continue;
    if (!v->is_boolean()) return std::string("\"") + key + "\" must be true or false";
    *out = v->get<bool>();
  }
  const auto page = j.find("page");
  if (page != j.end() && !page->is_null()) {
    if (!is_word(*page)) return "\"page\" must be the page's name (lower case, digits, _; at most 32 characters)";
    f.page = page->get<std::string>();
  }
  const auto cmd = j.find("cmd");
  if (cmd != j.end()) {
    if (*cmd == "release") {
      f.cmd = XrCommand::kRelease;
    } else if (*cmd == "end_session") {
      f.cmd = XrCommand::kEndSession;
    } else {
      return "\"cmd\" must be \"release\" or \"end_session\"";
    }
  }
  return "";
}

}  // namespace

std::optional<XrFrame> parse_xr_frame(std::string_view text, std::string* error) {
  std::string why;
  const json j = parse_json(text, JsonLimits{kXrMessageLimit, kXrMessageDepth}, why);
  auto fail = [&](const std::string& w) -> std::optional<XrFrame> {
    if (error) *error = w;
    return std::nullopt;
  };
  if (j.is_discarded()) return fail(why);
  if (!j.is_object()) return fail("an XR message is a JSON object {\"xr\": 1, ...}");
  const auto ver = j.find("xr");
  if (ver == j.end() || !ver->is_number_integer() || ver->get<long>() != 1) return fail("\"xr\" must be 1 (the message version)");
  XrFrame f;
  const auto t = j.find("t");
  if (t == j.end() || !finite_number(*t, f.t_page) || f.t_page < 0) return fail("\"t\" must be the page's time, seconds >= 0");
  if (const std::string bad = read_flags(j, f); !bad.empty()) return fail(bad);
  if (f.cmd != XrCommand::kNone) return f;  // a command: nothing else is read
  const auto head = j.find("head");
  if (head == j.end()) return fail("\"head\" (the headset's pose) is missing");
  if (!read_pose(*head, "head", f.head, error)) return std::nullopt;
  const char* sides[2] = {"right", "left"};
  for (int s = 0; s < 2; ++s) {
    const auto g = j.find(sides[s]);
    if (g == j.end() || g->is_null()) continue;
    XrPose pose;
    if (!read_pose(*g, sides[s], pose, error)) return std::nullopt;
    f.grip[static_cast<std::size_t>(s)] = pose;
  }
  const auto hands = j.find("hands");
  if (hands != j.end() && !hands->is_null()) {
    if (!hands->is_object()) return fail("\"hands\" must be an object {\"right\": [...], \"left\": [...]}");
    for (int s = 0; s < 2; ++s) {
      const auto h = hands->find(sides[s]);
      if (h == hands->end() || h->is_null()) continue;
      hand::XrHandPoses poses;
      if (!read_hand(*h, sides[s], poses, error)) return std::nullopt;
      f.hand[static_cast<std::size_t>(s)] = poses;
    }
  }
  const auto pose = j.find("hand_pose");
  if (pose != j.end() && !pose->is_null()) {
    if (!is_word(*pose)) return fail("\"hand_pose\" must be a pose's name (lower case, digits, _; at most 32 characters)");
    f.hand_pose = pose->get<std::string>();
  }
  return f;
}

Pose xr_to_world(const XrPose& x) noexcept {
  const Eigen::Matrix3d A = R_WX();
  Pose out;
  out.p = A * x.p;
  out.R = A * x.q.toRotationMatrix();  // the device's own axes kept: the calibration takes them
  return out;
}

hand::XrHandPoses xr_hand_to_world(const hand::XrHandPoses& x) noexcept {
  const Eigen::Matrix3d A = R_WX();
  hand::XrHandPoses out;
  for (std::size_t k = 0; k < out.size(); ++k) {
    out[k].p = A * x[k].p;
    out[k].R = A * x[k].R;
  }
  return out;
}

XrOperator::XrOperator(XrOperatorOptions options, std::array<ArmParams, 2> robot_arms)
    : o_(std::move(options)), arms_(robot_arms) {
  model_.torso_reference = true;
  hands_.torso_reference = true;
  for (auto& a : hands_.arms) {  // the WebXR wrist joint's frame: +Z toward the elbow, +Y the back of the hand
    a.axis_T = Eigen::Vector3d::UnitZ();
    a.x_T = Eigen::Vector3d::UnitY();
    a.p_TE = o_.hand_forearm * a.axis_T;
    a.upper_arm = o_.upper_arm;
  }
}

Pose XrOperator::torso(const XrFrame& f) const noexcept {
  Pose C;
  C.R = rot_z(yaw_);
  C.p = xr_to_world(f.head).p + C.R * o_.offset_H;
  return C;
}

Eigen::Matrix3d XrOperator::head_axes(const XrPose& head) noexcept {
  // ulna's X, Y, Z in the headset's WebXR axes (X right, Y up, -Z where it looks)
  Eigen::Matrix3d M;
  M.col(0) = Eigen::Vector3d(0, 0, -1);
  M.col(1) = Eigen::Vector3d(-1, 0, 0);
  M.col(2) = Eigen::Vector3d(0, 1, 0);
  return xr_to_world(head).R * M;
}

XrArmSource XrOperator::arm_source(const XrFrame& f, int side) const noexcept {
  const auto s = static_cast<std::size_t>(side);
  if (f.grip[s] && (controller_cal_[s] || !calibrated_)) return XrArmSource::kController;
  return f.hand[s] ? XrArmSource::kHand : XrArmSource::kNone;
}

namespace {

std::string fmt(double v, int decimals = 2) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

/// Pose a in the frame of b: b⁻¹ a.
Pose relative(const Pose& b, const Pose& a) noexcept { return Pose{b.R.transpose() * a.R, b.R.transpose() * (a.p - b.p)}; }
Pose compose(const Pose& a, const Pose& b) noexcept { return Pose{a.R * b.R, a.p + a.R * b.p}; }

}  // namespace

std::optional<std::string> XrOperator::check_pose(const XrFrame& f) const {
  const char* names[2] = {"right", "left"};
  const Pose H = xr_to_world(f.head);
  if (H.p.z() < check_.min_head || H.p.z() > check_.max_head) {
    return "the headset is " + fmt(H.p.z()) + " m above the floor (a person's is " + fmt(check_.min_head, 1) + " to " +
           fmt(check_.max_head, 1) + " m): stand or sit upright, with the floor set (local-floor)";
  }
  const Pose C = torso(f);
  std::array<Eigen::Vector3d, 2> d;  // each side's controller (or wrist) in C [m]
  for (int s = 0; s < 2; ++s) {
    const auto side = static_cast<std::size_t>(s);
    const bool grip = f.grip[side].has_value();
    const Eigen::Vector3d p_W = grip ? xr_to_world(*f.grip[side]).p : Eigen::Vector3d(R_WX() * (*f.hand[side])[0].p);
    d[side] = C.R.transpose() * (p_W - C.p);
    const double L = o_.upper_arm + (grip ? o_.forearm : o_.hand_forearm), drop = -d[side].z();
    const std::string what = std::string("the ") + names[s] + (grip ? " controller" : " wrist");
    if (drop < (1.0 - check_.arm_tolerance) * L || drop > (1.0 + check_.arm_tolerance) * L) {
      return what + " is " + fmt(drop) + " m below the shoulders (an arm of " + fmt(L) + " m hanging puts it " +
             fmt((1.0 - check_.arm_tolerance) * L) + " to " + fmt((1.0 + check_.arm_tolerance) * L) +
             " m below): let both arms hang straight, palms back";
    }
    const double tilt = std::atan2(std::abs(d[side].x()), drop);
    if (tilt > check_.max_from_vertical) {
      return std::string("the ") + names[s] + " arm is " + fmt(tilt * 180.0 / std::numbers::pi, 0) + "° from vertical (at most " +
             fmt(check_.max_from_vertical * 180.0 / std::numbers::pi, 0) + "°): let both arms hang straight, palms back";
    }
    const double out = s == 0 ? -d[side].y() : d[side].y();  // toward its own side
    if (out < check_.min_half_width || out > check_.max_half_width) {
      return what + " is " + fmt(out) + " m " + (out < 0 ? "across the body" : "out to its side") +
             " (a hanging arm's: " + fmt(check_.min_half_width) + " to " + fmt(check_.max_half_width) +
             " m; are the controllers swapped?)";
    }
  }
  const double width = d[1].y() - d[0].y(), uneven = std::abs(d[1].z() - d[0].z());
  if (width < check_.min_shoulders || width > check_.max_shoulders) {
    return "the two arms are " + fmt(width) + " m apart (one person's shoulders: " + fmt(check_.min_shoulders) + " to " +
           fmt(check_.max_shoulders) + " m)";
  }
  if (uneven > check_.max_uneven) {
    return "the two sides are " + fmt(uneven) + " m apart in height (at most " + fmt(check_.max_uneven) +
           " m): let both arms hang the same";
  }
  return std::nullopt;
}

bool XrOperator::calibrate(const XrFrame& f, std::string* why) {
  for (int s = 0; s < 2; ++s) {
    if (!f.grip[static_cast<std::size_t>(s)] && !f.hand[static_cast<std::size_t>(s)]) {
      if (why)
        *why = std::string("neither the ") + (s == 0 ? "right" : "left") +
               " controller nor that hand is tracked: both arms are needed to calibrate";
      return false;
    }
  }
  // the heading: where the headset looks (its −Z), level
  const Pose H = xr_to_world(f.head);
  const Eigen::Vector3d look = H.R * Eigen::Vector3d(0, 0, -1);
  if (std::hypot(look.x(), look.y()) < 0.2) {
    if (why) *why = "the headset looks straight up or down: look ahead to calibrate";
    return false;
  }
  XrOperator next = *this;
  next.yaw_ = std::atan2(look.y(), look.x());
  if (const auto bad = next.check_pose(f)) {  // the pose is verified before it is taken
    if (why) *why = *bad;
    return false;
  }
  const Pose C = next.torso(f);
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ(), forward = C.R * Eigen::Vector3d::UnitX();
  next.points_.t_page = f.t_page;
  for (int s = 0; s < 2; ++s) {
    const auto side = static_cast<std::size_t>(s);
    // arm hanging straight: the elbow above the tracker, the shoulder above the elbow; palm
    // backward: the forearm frame's x is forward
    Eigen::Vector3d shoulder_W, tracker_W;
    double forearm = o_.forearm;
    next.controller_cal_[side] = f.grip[side].has_value();
    if (f.grip[side]) {
      const Pose T = xr_to_world(*f.grip[side]);
      op::OperatorArm& a = next.model_.arms[side];
      a.axis_T = T.R.transpose() * up;
      a.x_T = T.R.transpose() * forward;
      a.p_TE = o_.forearm * a.axis_T;
      a.upper_arm = o_.upper_arm;
      tracker_W = T.p;
    } else {  // the hand's wrist joint, its mounting its own
      tracker_W = R_WX() * (*f.hand[side])[0].p;
      forearm = o_.hand_forearm;
    }
    shoulder_W = tracker_W + (forearm + o_.upper_arm) * up;
    const Eigen::Vector3d p_CS = C.R.transpose() * (shoulder_W - C.p);
    next.model_.arms[side].p_CS = p_CS;
    next.hands_.arms[side].p_CS = p_CS;
    next.points_.shoulder_elbow_tracker[side] = {R_WX().transpose() * shoulder_W, R_WX().transpose() * (tracker_W + forearm * up),
                                                 R_WX().transpose() * tracker_W};
  }
  for (const op::OperatorModel* m : {&next.model_, &next.hands_}) {
    if (const char* bad = op::validate(*m)) {
      if (why) *why = std::string("the calibration is not a person's: ") + bad;
      return false;
    }
  }
  next.calibrated_ = true;
  next.anchor_C_ = {};
  *this = std::move(next);
  return true;
}

bool XrOperator::tracker_W(const XrFrame& f, int side, const Pose& C, Pose& T, bool& controller) const noexcept {
  const auto s = static_cast<std::size_t>(side);
  const XrArmSource src = arm_source(f, side);
  controller = src == XrArmSource::kController && calibrated_;
  if (controller) {
    T = xr_to_world(*f.grip[s]);
    return true;
  }
  if (!f.hand[s]) return false;
  T = hand_tracker(xr_hand_to_world(*f.hand[s]), side, C);
  return true;
}

void XrOperator::reanchor(const XrFrame& f, const std::array<Pose, 2>& held_C, std::array<bool, 2> sides) noexcept {
  const Pose C = torso(f);
  for (int s = 0; s < 2; ++s) {
    Pose T;
    bool controller = false;
    if (!sides[static_cast<std::size_t>(s)] || !calibrated_ || !tracker_W(f, s, C, T, controller)) continue;
    // held = anchor * now: from here the arm moves by the hand's motion in C
    const Pose now_C = relative(C, T);
    anchor_C_[static_cast<std::size_t>(s)] = compose(held_C[static_cast<std::size_t>(s)], relative(now_C, Pose{}));
  }
}

Pose XrOperator::hand_tracker(const hand::XrHandPoses& j, int side, const Pose& C) const noexcept {
  Pose T;
  T.p = j[0].p;
  T.R = j[0].R;  // the straight wrist: the wrist joint's frame is the tracker's
  if (o_.hand_estimate == HandForearm::kStraightWrist || !calibrated_) return T;
  const op::OperatorArm& a = hands_.arms[static_cast<std::size_t>(side)];
  const Eigen::Vector3d s = C.p + C.R * a.p_CS, w = T.p, e0 = T.p + T.R * a.p_TE;
  const double U = a.upper_arm, L = a.forearm();
  const Eigen::Vector3d c = w - s;
  const double D = c.norm();
  if (!(D > std::abs(U - L) + 1e-6)) return T;  // the wrist at the shoulder: no elbow to prefer
  // the elbows the lengths allow: a circle about the shoulder-wrist line (a point, the arm
  // straight, at or beyond its reach); the nearest to e0
  const Eigen::Vector3d n = c / D;
  const double along = std::min((U * U - L * L + D * D) / (2.0 * D), U);
  const double r = std::sqrt(std::max(0.0, U * U - along * along));
  const Eigen::Vector3d m = s + along * n;
  Eigen::Vector3d v = e0 - m;
  v -= v.dot(n) * n;
  const Eigen::Vector3d e = v.norm() > 1e-9 ? Eigen::Vector3d(m + r * v.normalized()) : m;
  const Eigen::Vector3d from = (e0 - w).normalized(), to = (e - w).normalized();
  // a wrist bends less than kMaxWristBend: the forearm turned toward that elbow by at most that
  // (continuous at the limit, and at the arm's reach)
  const double angle = std::acos(std::clamp(from.dot(to), -1.0, 1.0));
  if (!(angle > 1e-12)) return T;
  const Eigen::Quaterniond full = Eigen::Quaterniond::FromTwoVectors(from, to);
  const Eigen::Quaterniond turn = Eigen::Quaterniond::Identity().slerp(std::min(1.0, kMaxWristBend / angle), full);
  T.R = turn.toRotationMatrix() * T.R;
  return T;
}

XrInputs XrOperator::read(const XrFrame& f, double t) const noexcept {
  XrInputs in;
  const Pose C = torso(f);
  if (calibrated_) {
    in.head.t = t;
    in.head.q_CH = Eigen::Quaterniond(C.R.transpose() * head_axes(f.head)).normalized();
    in.have_head = true;
  }
  for (int s = 0; s < 2; ++s) {
    const auto side = static_cast<std::size_t>(s);
    const XrArmSource src = arm_source(f, s);
    in.source[side] = src;
    // the controller's forearm, once its mounting is calibrated; else the hand's estimated one
    Pose T;
    bool controller = false;
    const bool tracked = tracker_W(f, s, C, T, controller);
    if (calibrated_ && tracked) {
      in.X_CT[side] = compose(anchor_C_[side], relative(C, T));  // the clutch's anchor, in C
      in.tracker[side].t = t;
      in.tracker[side].X_ST =
          op::retarget(controller ? model_ : hands_, s, arms_[side], compose(C, in.X_CT[side]), C, o_.retarget).X_ST;
      in.have_tracker[side] = true;
    }
    if (f.hand[side]) {
      // the wrist's angles in the forearm actually tracked (not the anchored one)
      const Eigen::Matrix3d R_F = T.R * (controller ? model_ : hands_).arms[side].R_TF();
      hand::webxr_hand_angles(xr_hand_to_world(*f.hand[side]), s == 1, &R_F, in.hand[side]);
      in.have_hand[side] = true;
    }
  }
  return in;
}

void XrOperator::samples(const XrFrame& f, double t, std::array<TrackerSample, 2>& out,
                         std::array<bool, 2>& have) const noexcept {
  const XrInputs in = read(f, t);
  have = in.have_tracker;
  for (int s = 0; s < 2; ++s) {
    if (have[s]) out[s] = in.tracker[s];
  }
}

bool XrOperator::hand_angles(const XrFrame& f, int side, std::span<double, hand::kHumanJoints> out) const noexcept {
  const auto s = static_cast<std::size_t>(side);
  if (!f.hand[s]) return false;
  const XrInputs in = read(f, 0.0);
  std::copy(in.hand[s].begin(), in.hand[s].end(), out.begin());
  return true;
}

}  // namespace ulna::io

#include "io/bvh.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>
#include <stdexcept>

namespace ulna::io {
namespace {

Eigen::Matrix3d axis_rotation(int axis, double deg) {
  return Eigen::AngleAxisd(deg * std::numbers::pi / 180.0, Eigen::Vector3d::Unit(axis)).toRotationMatrix();
}

}  // namespace

int Bvh::joint_index(const std::string& name) const noexcept {
  for (std::size_t i = 0; i < joints.size(); ++i) {
    if (joints[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

void Bvh::pose(std::size_t k, std::vector<Eigen::Matrix3d>& R, std::vector<Eigen::Vector3d>& p) const {
  R.resize(joints.size());
  p.resize(joints.size());
  const std::vector<double>& row = frames.at(k);
  for (std::size_t j = 0; j < joints.size(); ++j) {
    const BvhJoint& J = joints[j];
    Eigen::Vector3d t = J.offset;
    Eigen::Matrix3d local = Eigen::Matrix3d::Identity();
    for (std::size_t c = 0; c < J.channels.size(); ++c) {
      const double v = row[static_cast<std::size_t>(J.first_channel) + c];
      const int ch = J.channels[c];
      if (ch < 3) {
        t[ch] = v;  // position channels replace the offset (the root's translation)
      } else {
        local = local * axis_rotation(ch - 3, v);  // rotations compose in the listed order
      }
    }
    if (J.parent < 0) {
      R[j] = local;
      p[j] = t;
    } else {
      R[j] = R[J.parent] * local;
      p[j] = p[J.parent] + R[J.parent] * t;
    }
  }
}

Bvh read_bvh(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw std::runtime_error("cannot open BVH file " + path);
  Bvh b;
  std::string tok;
  long line = 1;
  auto next = [&]() -> std::string {
    std::string s;
    char c;
    while (f.get(c)) {
      if (c == '\n') ++line;
      if (std::isspace(static_cast<unsigned char>(c))) {
        if (!s.empty()) return s;
        continue;
      }
      s += c;
    }
    return s;
  };
  auto fail = [&](const std::string& why) { throw std::runtime_error(path + ":" + std::to_string(line) + ": " + why); };
  if (next() != "HIERARCHY") fail("expected HIERARCHY");
  std::vector<int> stack;
  int channels = 0;
  bool end_site = false;
  for (tok = next(); tok != "MOTION"; tok = next()) {
    if (tok.empty()) fail("unexpected end of file (no MOTION)");
    if (tok == "ROOT" || tok == "JOINT") {
      BvhJoint j;
      j.name = next();
      j.parent = stack.empty() ? -1 : stack.back();
      b.joints.push_back(j);
      if (next() != "{") fail("expected { after " + j.name);
      stack.push_back(static_cast<int>(b.joints.size()) - 1);
    } else if (tok == "End") {
      next();  // Site
      if (next() != "{") fail("expected { after End Site");
      end_site = true;
    } else if (tok == "OFFSET") {
      Eigen::Vector3d o;
      for (int i = 0; i < 3; ++i) o[i] = std::stod(next());
      if (!end_site) b.joints[stack.back()].offset = o;
    } else if (tok == "CHANNELS") {
      const int n = std::stoi(next());
      BvhJoint& j = b.joints[stack.back()];
      j.first_channel = channels;
      for (int i = 0; i < n; ++i) {
        const std::string c = next();
        const int axis = c[0] - 'X';
        if (axis < 0 || axis > 2 || c.size() < 9) fail("unknown channel " + c);
        j.channels.push_back(c.find("position") != std::string::npos ? axis : 3 + axis);
      }
      channels += n;
    } else if (tok == "}") {
      if (end_site) {
        end_site = false;
      } else {
        if (stack.empty()) fail("unbalanced }");
        stack.pop_back();
      }
    } else {
      fail("unexpected \"" + tok + "\"");
    }
  }
  if (next() != "Frames:") fail("expected Frames:");
  const long frames = std::stol(next());
  if (next() != "Frame" || next() != "Time:") fail("expected Frame Time:");
  b.frame_time = std::stod(next());
  for (long k = 0; k < frames; ++k) {
    std::vector<double> row(static_cast<std::size_t>(channels));
    for (int c = 0; c < channels; ++c) {
      const std::string v = next();
      if (v.empty()) fail("frame " + std::to_string(k) + " is short");
      row[c] = std::stod(v);
    }
    b.frames.push_back(std::move(row));
  }
  return b;
}

Eigen::Matrix3d bvh_to_ulna() noexcept {
  Eigen::Matrix3d P;
  P << 0, 0, 1,  // ulna X (forward) = BVH Z
      1, 0, 0,   // ulna Y (left)    = BVH X
      0, 1, 0;   // ulna Z (up)      = BVH Y
  return P;
}

Eigen::Matrix3d bvh_to_ulna(const Bvh& b, const std::string& right_arm, const std::string& left_arm) {
  const int r = b.joint_index(right_arm), l = b.joint_index(left_arm);
  if (r < 0 || l < 0) return bvh_to_ulna();
  auto rest = [&](int j) {  // the rest pose: offsets only
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    for (; j >= 0; j = b.joints[j].parent) p += b.joints[j].offset;
    return p;
  };
  const Eigen::Vector3d up(0, 1, 0);
  Eigen::Vector3d left = rest(l) - rest(r);
  left -= left.dot(up) * up;
  if (left.norm() < 1e-9) return bvh_to_ulna();
  left.normalize();
  const Eigen::Vector3d forward = left.cross(up);
  Eigen::Matrix3d P;
  P.row(0) = forward.transpose();
  P.row(1) = left.transpose();
  P.row(2) = up.transpose();
  return P;
}

BvhImport import_bvh(const Bvh& b, const BvhImportOptions& o) {
  auto need = [&](const std::string& name) {
    const int i = b.joint_index(name);
    if (i < 0) throw std::runtime_error("the BVH skeleton has no joint \"" + name + "\" (set the bone names)");
    return i;
  };
  const int chest = need(o.chest);
  const std::array<std::array<int, 3>, 2> arm = {{{need(o.right_arm), need(o.right_forearm), need(o.right_hand)},
                                                  {need(o.left_arm), need(o.left_forearm), need(o.left_hand)}}};
  const Eigen::Matrix3d P = bvh_to_ulna(b, o.right_arm, o.left_arm);
  BvhImport out;
  out.op.torso_reference = true;
  std::vector<Eigen::Matrix3d> R;
  std::vector<Eigen::Vector3d> p;
  std::array<double, 2> best_bend = {-1.0, -1.0};
  for (std::size_t k = 0; k < b.frames.size(); ++k) {
    b.pose(k, R, p);
    const double t = static_cast<double>(k) * b.frame_time;
    OperatorEvent torso;
    torso.t = t;
    torso.type = OperatorEvent::Type::kTorso;
    torso.torso.R = P * R[chest] * P.transpose();
    torso.torso.p = o.scale * (P * p[chest]);
    out.session.events.push_back(torso);
    for (int s = 0; s < 2; ++s) {
      const Eigen::Vector3d shoulder = o.scale * (P * p[arm[s][0]]), elbow = o.scale * (P * p[arm[s][1]]),
                            wrist = o.scale * (P * p[arm[s][2]]);
      // the tracker: the forearm bone's frame, on the wrist
      OperatorEvent e;
      e.t = t;
      e.side = s;
      e.type = OperatorEvent::Type::kTracker;
      e.world = true;
      e.tracker.t = t;
      e.tracker.X_ST.R = P * R[arm[s][1]] * P.transpose();
      e.tracker.X_ST.p = wrist;
      out.session.events.push_back(e);
      op::OperatorArm& a = out.op.arms[s];
      if (k == 0) {  // the skeleton is rigid: its lengths and the shoulder in the chest frame
        a.upper_arm = (elbow - shoulder).norm();
        a.p_TE = e.tracker.X_ST.R.transpose() * (elbow - wrist);
        a.axis_T = a.p_TE.normalized();
        a.p_CS = torso.torso.R.transpose() * (shoulder - torso.torso.p);
      }
      // The forearm roll zero: the forearm frame of a bent elbow (z to the elbow, y the
      // flexion axis), as the robot's q4 bends it, from the frame with the most bend.
      const Eigen::Vector3d z = (elbow - wrist).normalized(), up = (shoulder - elbow).normalized();
      const Eigen::Vector3d yv = z.cross(up);
      if (yv.norm() > best_bend[s]) {
        best_bend[s] = yv.norm();
        const Eigen::Vector3d y = yv.normalized();
        a.x_T = e.tracker.X_ST.R.transpose() * y.cross(z);  // x = y cross z, in the tracker frame
      }
    }
  }
  return out;
}

}  // namespace ulna::io

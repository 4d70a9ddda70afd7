#include "io/bvh.hpp"

#include "io/session_json.hpp"

#include <Eigen/Geometry>
#include <charconv>
#include <istream>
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

namespace {

/// The BVH text as tokens with their line numbers; every failure names the line.
class BvhTokens {
 public:
  BvhTokens(std::istream& in, std::string name) : in_(in), name_(std::move(name)) {}

  /// The next whitespace-separated token, or "" at the end of the file.
  std::string next() {
    std::string s;
    int c;
    while ((c = in_.get()) != std::char_traits<char>::eof()) {
      if (c == '\n') {
        if (!s.empty()) {
          in_.unget();  // the line ends after this token
          return s;
        }
        ++line_;
        continue;
      }
      if (std::isspace(c)) {
        if (!s.empty()) return s;
        continue;
      }
      if (s.size() >= kMaxToken) fail("a token longer than " + std::to_string(kMaxToken) + " characters");
      s += static_cast<char>(c);
    }
    return s;
  }

  /// The rest of the current line (after the last token read), for the motion rows.
  bool rest_of_line(std::string& out) {
    out.clear();
    int c;
    bool any = false;
    while ((c = in_.get()) != std::char_traits<char>::eof()) {
      any = true;
      if (c == '\n') {
        ++line_;
        return true;
      }
      if (out.size() >= kMaxLine) fail("a motion line longer than " + std::to_string(kMaxLine) + " characters");
      out += static_cast<char>(c);
    }
    return any;
  }

  [[noreturn]] void fail(const std::string& why, long line = 0) const {
    throw std::runtime_error(name_ + ":" + std::to_string(line > 0 ? line : line_) + ": " + why);
  }

  /// A finite number; a failure names `line` (0: the current one).
  double number(const std::string& tok, const char* what, long line = 0) const {
    double v = 0.0;
    const auto [end, ec] = std::from_chars(tok.data(), tok.data() + tok.size(), v);
    if (ec != std::errc() || end != tok.data() + tok.size()) {
      fail(std::string("expected a number (") + what + "), got \"" + tok.substr(0, 40) + "\"", line);
    }
    if (!std::isfinite(v)) fail(std::string("not a finite number (") + what + "): \"" + tok.substr(0, 40) + "\"", line);
    return v;
  }

  long integer(const std::string& tok, const char* what) const {
    long v = 0;
    const auto [end, ec] = std::from_chars(tok.data(), tok.data() + tok.size(), v);
    if (ec != std::errc() || end != tok.data() + tok.size()) fail(std::string("expected a whole number (") + what + "), got \"" + tok + "\"");
    return v;
  }

  long line() const noexcept { return line_; }

 private:
  static constexpr std::size_t kMaxToken = 256;
  static constexpr std::size_t kMaxLine = 1u << 20;
  std::istream& in_;
  std::string name_;
  long line_ = 1;
};

}  // namespace

Bvh read_bvh(std::istream& in, const std::string& name, std::size_t size_bytes) {
  BvhTokens tk(in, name);
  Bvh b;
  if (tk.next() != "HIERARCHY") tk.fail("expected HIERARCHY");
  std::vector<int> stack;   // the open joints
  int channels = 0;
  bool end_site = false;    // inside an End Site's braces
  std::vector<char> has_offset, has_channels;
  std::string tok;
  for (tok = tk.next(); tok != "MOTION"; tok = tk.next()) {
    if (tok.empty()) tk.fail("unexpected end of file (no MOTION)");
    if (tok == "ROOT" || tok == "JOINT") {
      if (end_site) tk.fail(tok + " inside an End Site");
      if (tok == "ROOT" && !stack.empty()) tk.fail("ROOT inside another joint");
      if (tok == "JOINT" && stack.empty()) tk.fail("JOINT outside the ROOT");
      if (b.joints.size() >= kMaxBvhJoints) tk.fail("more than " + std::to_string(kMaxBvhJoints) + " joints");
      BvhJoint j;
      j.name = tk.next();
      if (j.name.empty() || j.name == "{") tk.fail(tok + " without a name");
      j.parent = stack.empty() ? -1 : stack.back();
      if (b.joint_index(j.name) >= 0) tk.fail("a second joint named \"" + j.name + "\"");
      b.joints.push_back(j);
      has_offset.push_back(0);
      has_channels.push_back(0);
      if (tk.next() != "{") tk.fail("expected { after " + j.name);
      stack.push_back(static_cast<int>(b.joints.size()) - 1);
    } else if (tok == "End") {
      if (stack.empty() || end_site) tk.fail("End Site outside a joint");
      if (tk.next() != "Site") tk.fail("expected End Site");
      if (tk.next() != "{") tk.fail("expected { after End Site");
      end_site = true;
    } else if (tok == "OFFSET") {
      if (stack.empty()) tk.fail("OFFSET outside a joint");
      Eigen::Vector3d o;
      for (int i = 0; i < 3; ++i) o[i] = tk.number(tk.next(), "OFFSET");
      if (!end_site) {
        if (has_offset[stack.back()]) tk.fail("a second OFFSET for joint \"" + b.joints[stack.back()].name + "\"");
        has_offset[stack.back()] = 1;
        b.joints[stack.back()].offset = o;
      }
    } else if (tok == "CHANNELS") {
      if (stack.empty() || end_site) tk.fail("CHANNELS outside a joint");
      BvhJoint& j = b.joints[stack.back()];
      if (has_channels[stack.back()]) tk.fail("a second CHANNELS line for joint \"" + j.name + "\"");
      has_channels[stack.back()] = 1;
      const long n = tk.integer(tk.next(), "the number of channels");
      if (n < 0 || n > 6) tk.fail("CHANNELS " + std::to_string(n) + ": a joint has 0 to 6 channels");
      j.first_channel = channels;
      for (long i = 0; i < n; ++i) {
        const std::string c = tk.next();
        const bool pos = c.size() == 9 && c.compare(1, 8, "position") == 0;
        const bool rot = c.size() == 9 && c.compare(1, 8, "rotation") == 0;
        const int axis = c.empty() ? -1 : c[0] - 'X';
        if ((!pos && !rot) || axis < 0 || axis > 2) tk.fail("unknown channel \"" + c + "\"");
        j.channels.push_back(pos ? axis : 3 + axis);
      }
      channels += static_cast<int>(n);
    } else if (tok == "}") {
      if (end_site) {
        end_site = false;
      } else {
        if (stack.empty()) tk.fail("unbalanced }");
        stack.pop_back();
      }
    } else {
      tk.fail("unexpected \"" + tok + "\"");
    }
  }
  if (!stack.empty() || end_site) tk.fail("MOTION before the hierarchy's braces are closed");
  if (b.joints.empty()) tk.fail("no ROOT joint");
  if (channels == 0) tk.fail("no joint has CHANNELS: the file has no motion");
  if (tk.next() != "Frames:") tk.fail("expected Frames:");
  const long frames = tk.integer(tk.next(), "Frames:");
  if (frames < 1) tk.fail("Frames: " + std::to_string(frames) + ": a clip needs at least one frame");
  // every value takes at least two bytes (a digit and a separator): a frame count that the
  // file cannot hold is refused before anything is allocated for it
  if (frames > kMaxBvhFrames || static_cast<double>(frames) * channels * 2.0 > static_cast<double>(size_bytes) + 2.0) {
    tk.fail("Frames: " + std::to_string(frames) + " x " + std::to_string(channels) + " channels cannot be in a file of " +
            std::to_string(size_bytes) + " bytes (or exceeds the limit of " + std::to_string(kMaxBvhFrames) + " frames)");
  }
  if (tk.next() != "Frame" || tk.next() != "Time:") tk.fail("expected Frame Time:");
  b.frame_time = tk.number(tk.next(), "Frame Time");
  if (!(b.frame_time > 0.0) || b.frame_time > 10.0) tk.fail("Frame Time must be in (0, 10] s");
  std::string row_text;
  tk.rest_of_line(row_text);  // the end of the Frame Time line
  if (row_text.find_first_not_of(" \t\r") != std::string::npos) tk.fail("unexpected text after Frame Time");
  b.frames.reserve(static_cast<std::size_t>(frames));
  while (static_cast<long>(b.frames.size()) < frames) {
    const long row_line = tk.line();
    if (!tk.rest_of_line(row_text)) {
      tk.fail("the file ends after " + std::to_string(b.frames.size()) + " of the " + std::to_string(frames) +
              " frames that Frames: says");
    }
    if (row_text.find_first_not_of(" \t\r") == std::string::npos) continue;
    std::vector<double> row;
    row.reserve(static_cast<std::size_t>(channels));
    std::size_t p = 0;
    for (;;) {
      p = row_text.find_first_not_of(" \t\r", p);
      if (p == std::string::npos) break;
      const std::size_t e = std::min(row_text.find_first_of(" \t\r", p), row_text.size());
      if (static_cast<int>(row.size()) == channels) {
        tk.fail("frame " + std::to_string(b.frames.size()) + " has more than the hierarchy's " + std::to_string(channels) +
                    " channel values",
                row_line);
      }
      row.push_back(tk.number(row_text.substr(p, e - p), "a channel value", row_line));
      p = e;
    }
    if (static_cast<int>(row.size()) != channels) {
      tk.fail("frame " + std::to_string(b.frames.size()) + " has " + std::to_string(row.size()) +
                  " values; the hierarchy has " + std::to_string(channels) + " channels",
              row_line);
    }
    b.frames.push_back(std::move(row));
  }
  std::string extra;
  for (long extra_line = tk.line(); tk.rest_of_line(extra); extra_line = tk.line()) {
    if (extra.find_first_not_of(" \t\r") != std::string::npos) {
      tk.fail("more frame lines than Frames: " + std::to_string(frames) + " says", extra_line);
    }
  }
  return b;
}

Bvh read_bvh(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error("cannot open BVH file " + path);
  f.seekg(0, std::ios::end);
  const auto size = static_cast<std::size_t>(std::max<std::streamoff>(0, f.tellg()));
  f.seekg(0, std::ios::beg);
  if (size > kMaxBvhBytes) {
    throw std::runtime_error(path + ": " + std::to_string(size) + " bytes; the limit for a BVH file is " +
                             std::to_string(kMaxBvhBytes));
  }
  return read_bvh(f, path, size);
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
  if (3 * b.frames.size() > kMaxSessionEvents) {  // a torso and two tracker samples per frame
    throw std::runtime_error("the BVH clip has " + std::to_string(b.frames.size()) + " frames; a session holds at most " +
                             std::to_string(kMaxSessionEvents / 3) + " (cut the clip)");
  }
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
        const auto& names = s == 0 ? std::array{o.right_arm, o.right_forearm, o.right_hand}
                                   : std::array{o.left_arm, o.left_forearm, o.left_hand};
        for (int bone = 0; bone < 2; ++bone) {
          const double len = ((bone == 0 ? elbow : wrist) - (bone == 0 ? shoulder : elbow)).norm();
          if (!(len > 1e-4) || !std::isfinite(len)) {
            throw std::runtime_error("the BVH bone from \"" + names[bone] + "\" to \"" + names[bone + 1] + "\" has length " +
                                     std::to_string(len) + " m: not an arm (check the bone names and --scale)");
          }
        }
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

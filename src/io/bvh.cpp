#include "io/bvh.hpp"

#include "io/session_json.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cctype>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <istream>
#include <cmath>
#include <fstream>
#include <numbers>
#include <optional>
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
      for (int i = 0; i < 3; ++i) {
        o[i] = tk.number(tk.next(), "OFFSET");
        if (std::abs(o[i]) > kMaxBvhCoordinate) tk.fail("an OFFSET of " + std::to_string(o[i]) + " units is not a body's (at most 1e7)");
      }
      if (end_site) {  // the tip of the chain (a head's top, a fingertip)
        b.joints[stack.back()].has_end_site = true;
        b.joints[stack.back()].end_site = o;
      } else {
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
  std::vector<char> rotation_channel(static_cast<std::size_t>(channels), 0);
  for (const auto& j : b.joints) {
    for (std::size_t c = 0; c < j.channels.size(); ++c) rotation_channel[static_cast<std::size_t>(j.first_channel) + c] = j.channels[c] >= 3;
  }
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
      const double v = tk.number(row_text.substr(p, e - p), "a channel value", row_line);
      const bool rotation = rotation_channel[row.size()] != 0;
      if (std::abs(v) > (rotation ? kMaxBvhAngle : kMaxBvhCoordinate)) {
        tk.fail("frame " + std::to_string(b.frames.size()) + ", channel " + std::to_string(row.size() + 1) + ": " +
                    (rotation ? "a rotation of " + std::to_string(v) + " degrees (at most 1e5)"
                              : "a position of " + std::to_string(v) + " units (at most 1e7)"),
                row_line);
      }
      row.push_back(v);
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

Eigen::Matrix3d bvh_to_ulna(const Bvh& b, int right_arm, int left_arm, std::size_t k, const Eigen::Vector3d& up_axis) {
  if (right_arm < 0 || left_arm < 0 || k >= b.frames.size()) return bvh_to_ulna();
  std::vector<Eigen::Matrix3d> R;
  std::vector<Eigen::Vector3d> p;
  b.pose(k, R, p);
  const Eigen::Vector3d up = up_axis.normalized();
  Eigen::Vector3d left = p[left_arm] - p[right_arm];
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

namespace {

/// A bone name for matching: after any "prefix:" (mixamorig:), lower case, letters and digits only.
std::string normalized(const std::string& name) {
  std::string n = name.substr(name.rfind(':') == std::string::npos ? 0 : name.rfind(':') + 1), out;
  for (char c : n) {
    if (std::isalnum(static_cast<unsigned char>(c))) out += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  }
  return out;
}

enum class Role { kNone, kHand, kForearm, kUpperArm, kShoulder, kNeck, kHead };

bool has(const std::string& s, const char* w) { return s.find(w) != std::string::npos; }

/// The side (0 right, 1 left, -1 none) and what the name says the bone is.
std::pair<int, Role> classify(const std::string& name) {
  std::string n = normalized(name);
  for (const char* finger : {"thumb", "index", "middle", "ring", "pinky", "little", "finger", "carpal"}) {
    if (has(n, finger)) return {-1, Role::kNone};
  }
  if (has(n, "neck")) return {-1, Role::kNeck};
  if (has(n, "head")) return {-1, Role::kHead};
  int side = -1;
  static const std::pair<const char*, Role> kRoles[] = {
      {"forearm", Role::kForearm},   {"lowerarm", Role::kForearm}, {"elbow", Role::kForearm}, {"hand", Role::kHand},
      {"wrist", Role::kHand},        {"upperarm", Role::kUpperArm}, {"shldr", Role::kUpperArm}, {"humerus", Role::kUpperArm},
      {"arm", Role::kUpperArm},      {"shoulder", Role::kShoulder}, {"clavicle", Role::kShoulder}, {"collar", Role::kShoulder}};
  for (const auto& [word, role] : kRoles) {
    const auto at = n.find(word);
    if (at == std::string::npos) continue;
    std::string rest = n.substr(0, at) + "|" + n.substr(at + std::strlen(word));  // the side is in what is left
    if (has(rest, "right")) side = 0;
    else if (has(rest, "left")) side = 1;
    else if (rest.front() == 'r' || rest.back() == 'r') side = 0;
    else if (rest.front() == 'l' || rest.back() == 'l') side = 1;
    return {side, role};
  }
  return {-1, Role::kNone};
}

bool descends(const Bvh& b, int j, int ancestor) {
  for (int k = b.joints[j].parent; k >= 0; k = b.joints[k].parent) {
    if (k == ancestor) return true;
  }
  return false;
}

int by_name(const Bvh& b, const std::string& name, const char* what) {
  const int i = b.joint_index(name);
  if (i < 0) throw std::runtime_error("the BVH skeleton has no joint \"" + name + "\" (the " + what + " given)");
  return i;
}

/// One arm's bones: the hand by name, then its forearm and upper arm up the hierarchy.
void find_arm(const Bvh& b, int s, BvhBones& out) {
  const char* side = s == 0 ? "right" : "left";
  int hand = -1;
  for (std::size_t j = 0; j < b.joints.size() && hand < 0; ++j) {
    const auto [sd, role] = classify(b.joints[j].name);
    if (sd == s && role == Role::kHand) hand = static_cast<int>(j);
  }
  if (hand < 0) {
    throw std::runtime_error(std::string("the BVH skeleton has no ") + side + " hand: looked for " + side +
                             "-side bones named like Hand or Wrist (RightHand, Hand_R, rHand, mixamorig:RightHand, "
                             "RightWrist); name it with --" + side + "-hand");
  }
  // the forearm: the ancestor nearest the root named like one (a twist bone between keeps the
  // name), else the hand's parent; the upper arm: the forearm's nearest ancestor named like one,
  // else its parent (in RightShoulder/RightElbow/RightWrist the shoulder is the upper arm)
  int forearm = -1, upper = -1;
  for (int k = b.joints[hand].parent; k >= 0; k = b.joints[k].parent) {
    if (classify(b.joints[k].name).second == Role::kForearm) forearm = k;
  }
  if (forearm < 0) forearm = b.joints[hand].parent;
  for (int k = forearm < 0 ? -1 : b.joints[forearm].parent; k >= 0 && upper < 0; k = b.joints[k].parent) {
    if (classify(b.joints[k].name).second == Role::kUpperArm) upper = k;
  }
  if (upper < 0 && forearm >= 0) upper = b.joints[forearm].parent;
  if (forearm < 0 || upper < 0) {
    throw std::runtime_error(std::string("the BVH skeleton's ") + side + " hand \"" + b.joints[hand].name +
                             "\" has no forearm and upper arm above it");
  }
  out.hand[s] = hand;
  out.forearm[s] = forearm;
  out.upper_arm[s] = upper;
}

}  // namespace

BvhBones find_bones(const Bvh& b, const BvhImportOptions& o) {
  BvhBones out;
  for (int s = 0; s < 2; ++s) {
    const std::string& given_hand = s == 0 ? o.right_hand : o.left_hand;
    const std::string& given_forearm = s == 0 ? o.right_forearm : o.left_forearm;
    const std::string& given_arm = s == 0 ? o.right_arm : o.left_arm;
    if (given_hand.empty() || given_forearm.empty() || given_arm.empty()) find_arm(b, s, out);
    if (!given_hand.empty()) out.hand[s] = by_name(b, given_hand, "hand");
    if (!given_forearm.empty()) out.forearm[s] = by_name(b, given_forearm, "forearm");
    if (!given_arm.empty()) out.upper_arm[s] = by_name(b, given_arm, "upper arm");
  }
  out.hips = 0;
  if (!o.chest.empty()) {
    out.chest = by_name(b, o.chest, "chest");
  } else {  // where the two arms meet
    for (int k = b.joints[out.upper_arm[0]].parent; k >= 0 && out.chest < 0; k = b.joints[k].parent) {
      if (descends(b, out.upper_arm[1], k)) out.chest = k;
    }
    if (out.chest < 0) throw std::runtime_error("the BVH skeleton's arms do not meet in one body (no common chest bone)");
  }
  for (std::size_t j = 0; j < b.joints.size(); ++j) {  // the neck and the head, above the chest
    const Role role = classify(b.joints[j].name).second;
    if (role == Role::kNeck && out.neck < 0 && descends(b, static_cast<int>(j), out.chest)) out.neck = static_cast<int>(j);
    if (role == Role::kHead && out.head < 0) out.head = static_cast<int>(j);
  }
  const char* side[2] = {"right", "left"};
  out.matched.push_back({"hips", b.joints[out.hips].name});
  out.matched.push_back({"chest", b.joints[out.chest].name});
  if (out.neck >= 0) out.matched.push_back({"neck", b.joints[out.neck].name});
  if (out.head >= 0) out.matched.push_back({"head", b.joints[out.head].name});
  for (int s = 0; s < 2; ++s) {
    out.matched.push_back({std::string(side[s]) + "_upper_arm", b.joints[out.upper_arm[s]].name});
    out.matched.push_back({std::string(side[s]) + "_forearm", b.joints[out.forearm[s]].name});
    out.matched.push_back({std::string(side[s]) + "_hand", b.joints[out.hand[s]].name});
  }
  return out;
}

BvhUnits bvh_units(const Bvh& b, const BvhBones& bones, std::size_t k) {
  std::vector<Eigen::Matrix3d> R;
  std::vector<Eigen::Vector3d> p;
  b.pose(k, R, p);
  // bone lengths from the pose (position channels may replace the offsets)
  auto chain = [&](int from, int to) {  // the length of the bones from an ancestor down to a joint
    double len = 0;
    for (int j = to; j >= 0 && j != from; j = b.joints[j].parent) {
      if (b.joints[j].parent >= 0) len += (p[j] - p[b.joints[j].parent]).norm();
    }
    return len;
  };
  double arm = 0.0;
  for (int s = 0; s < 2; ++s) arm = std::max(arm, chain(bones.upper_arm[s], bones.hand[s]));
  // height: the head's top (its end site) down to the farthest foot, along the bones
  double height = 0.0;
  if (bones.head >= 0) {
    const auto& head = b.joints[bones.head];
    double up = chain(bones.hips, bones.head) + (head.has_end_site ? head.end_site.norm() : 0.0);
    double leg = 0.0;
    for (std::size_t j = 0; j < b.joints.size(); ++j) {
      const int i = static_cast<int>(j);
      if (i == bones.hips || descends(b, i, bones.chest) || i == bones.chest || !descends(b, i, bones.hips)) continue;
      if (descends(b, bones.chest, i)) continue;  // on the spine
      double l = chain(bones.hips, i) + (b.joints[j].has_end_site ? b.joints[j].end_site.norm() : 0.0);
      leg = std::max(leg, l);
    }
    if (leg > 0) height = up + leg;
  }
  static const std::pair<const char*, double> kUnits[] = {{"m", 1.0}, {"cm", 0.01}, {"mm", 0.001}, {"inch", 0.0254}, {"CMU", 0.056444}};
  char buf[64];
  for (const auto& [name, scale] : kUnits) {
    if (height > 0 && height * scale >= 1.4 && height * scale <= 2.1) {
      std::snprintf(buf, sizeof buf, "height %.2f m", height * scale);
      return {scale, name, buf};
    }
  }
  for (const auto& [name, scale] : kUnits) {
    if (height <= 0 && arm * scale >= 0.4 && arm * scale <= 0.8) {
      std::snprintf(buf, sizeof buf, "arm %.2f m", arm * scale);
      return {scale, name, buf};
    }
  }
  std::snprintf(buf, sizeof buf, "%.4g", height > 0 ? height : arm);
  throw std::runtime_error(std::string("cannot tell the BVH file's units: the skeleton is ") + buf + " units " +
                           (height > 0 ? "tall" : "from shoulder to wrist") +
                           ", a person in none of m, cm, mm, inches or CMU units; give --scale (metres per unit)");
}

namespace {

/// Refuses arm bones without length (before the units are guessed from their lengths): in
/// the reference frame's pose, relative to the skeleton's extent.
void check_arm_bones(const Bvh& b, const BvhBones& B, std::size_t k) {
  std::vector<Eigen::Matrix3d> R;
  std::vector<Eigen::Vector3d> p;
  b.pose(k, R, p);
  double extent = 0.0;
  for (const auto& q : p) extent = std::max(extent, (q - p[0]).norm());
  const char* names[3] = {"upper arm", "forearm", "hand"};
  for (int s = 0; s < 2; ++s) {
    const int j[3] = {B.upper_arm[s], B.forearm[s], B.hand[s]};
    for (int bone = 0; bone < 2; ++bone) {
      const double len = (p[j[bone + 1]] - p[j[bone]]).norm();
      if (!(len > 1e-6 * extent)) {
        throw std::runtime_error("the BVH bone from \"" + b.joints[j[bone]].name + "\" (" + names[bone] + ") to \"" +
                                 b.joints[j[bone + 1]].name + "\" (" + names[bone + 1] + ") has no length at frame " +
                                 std::to_string(k) + ": not an arm (check the bone names)");
      }
    }
  }
}

/// The anatomical chest frame of a pose (ulna axes, metres): up from the hips to the neck
/// (else the chest), left along the shoulder line (right to left upper-arm joint) made
/// orthogonal to up, forward = left x up, at the midpoint of the shoulders. Empty when the
/// shoulders coincide or lie along the spine.
std::optional<Pose> anatomical_frame(const BvhBones& B, const Eigen::Matrix3d& P, const std::vector<Eigen::Vector3d>& p,
                                     double scale) {
  const Eigen::Vector3d sr = P * p[B.upper_arm[0]], sl = P * p[B.upper_arm[1]];
  const Eigen::Vector3d top = P * (B.neck >= 0 ? p[B.neck] : p[B.chest]);
  Eigen::Vector3d up = top - P * p[B.hips];
  if (!(up.norm() > 1e-9)) up = (sr + sl) / 2 - P * p[B.hips];  // no spine: to the shoulders
  if (!(up.norm() > 1e-9)) up = Eigen::Vector3d::UnitZ();
  up.normalize();
  Eigen::Vector3d left = sl - sr;
  left -= left.dot(up) * up;
  if (!(left.norm() > 1e-9)) return std::nullopt;
  left.normalize();
  Pose C;
  C.R.col(0) = left.cross(up);
  C.R.col(1) = left;
  C.R.col(2) = up;
  C.p = scale * (sr + sl) / 2;
  return C;
}

/// The file's up axis: given, or the one of +-X, +-Y, +-Z nearest the spine's mean direction
/// over the clip (BVH's is Y; some exporters write Z up).
BvhUp file_up(const Bvh& b, const BvhBones& B, const std::string& given) {
  static const std::pair<const char*, Eigen::Vector3d> kAxes[] = {
      {"+y", {0, 1, 0}}, {"+z", {0, 0, 1}}, {"+x", {1, 0, 0}}, {"-y", {0, -1, 0}}, {"-z", {0, 0, -1}}, {"-x", {-1, 0, 0}}};
  if (given != "auto") {
    for (const auto& [name, axis] : kAxes) {
      if (given == name || given == name + 1) return {axis, name, "--up"};
    }
    throw std::runtime_error("--up " + given + ": one of auto, y, z, x, -y, -z, -x");
  }
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  std::vector<Eigen::Matrix3d> R;
  std::vector<Eigen::Vector3d> p;
  const std::size_t n = b.frames.size(), step = std::max<std::size_t>(1, n / 200);
  for (std::size_t k = 0; k < n; k += step) {
    b.pose(k, R, p);
    const Eigen::Vector3d spine = (B.neck >= 0 ? p[B.neck] : p[B.chest]) - p[B.hips];
    if (spine.norm() > 1e-12) mean += spine.normalized();
  }
  if (!(mean.norm() > 1e-9)) return {kAxes[0].second, "+y", "BVH's convention (no spine to measure)"};
  int best = 0;
  for (int i = 1; i < 6; ++i) {
    if (kAxes[i].second.dot(mean) > kAxes[best].second.dot(mean)) best = i;
  }
  char buf[96];
  std::snprintf(buf, sizeof buf, "the spine's mean direction (%.0f deg from it)",
                std::acos(std::clamp(kAxes[best].second.dot(mean.normalized()), -1.0, 1.0)) * 180.0 / std::numbers::pi);
  return {kAxes[best].second, kAxes[best].first, buf};
}

}  // namespace

BvhImport import_bvh(const Bvh& b, const BvhImportOptions& o) {
  if (b.frames.empty()) throw std::runtime_error("the BVH clip has no frames");
  if (3 * b.frames.size() > kMaxSessionEvents) {  // a torso and two tracker samples per frame
    throw std::runtime_error("the BVH clip has " + std::to_string(b.frames.size()) + " frames; a session holds at most " +
                             std::to_string(kMaxSessionEvents / 3) + " (cut the clip)");
  }
  const long n = static_cast<long>(b.frames.size());
  const long kref = o.reference_frame < 0 ? n + o.reference_frame : o.reference_frame;
  if (kref < 0 || kref >= n) {
    throw std::runtime_error("reference frame " + std::to_string(o.reference_frame) + ": the clip has " + std::to_string(n) + " frames");
  }
  BvhImport out;
  out.bones = find_bones(b, o);
  out.reference_frame = static_cast<std::size_t>(kref);
  check_arm_bones(b, out.bones, out.reference_frame);
  out.units = o.scale > 0 ? BvhUnits{o.scale, "given", "--scale"} : bvh_units(b, out.bones, out.reference_frame);
  const BvhBones& B = out.bones;
  const double scale = out.units.scale;
  const std::array<std::array<int, 3>, 2> arm = {{{B.upper_arm[0], B.forearm[0], B.hand[0]}, {B.upper_arm[1], B.forearm[1], B.hand[1]}}};
  out.up = file_up(b, B, o.up);
  const Eigen::Matrix3d P = bvh_to_ulna(b, B.upper_arm[0], B.upper_arm[1], out.reference_frame, out.up.axis);
  std::vector<Eigen::Matrix3d> R;
  std::vector<Eigen::Vector3d> p;
  // the anatomical chest frame, from where the joints are: up along the spine (hips to neck,
  // else to the chest), left along the shoulder line, forward their cross product, at the
  // shoulders' midpoint; at the reference frame it is also held in the chest bone's frame
  // (for --chest-frame bone, and to report how far the bone's axes are from it)
  b.pose(out.reference_frame, R, p);
  const auto C_ref = anatomical_frame(B, P, p, scale);
  if (!C_ref) throw std::runtime_error("the BVH skeleton's shoulders are not apart at the reference frame");
  out.R_WC_reference = C_ref->R;
  const Eigen::Matrix3d R_bone_ref = P * R[B.chest] * P.transpose();
  const Eigen::Matrix3d R_bone_C = R_bone_ref.transpose() * C_ref->R;  // the anatomical frame in the chest bone's
  const Eigen::Vector3d p_bone_C = R_bone_ref.transpose() * (C_ref->p - scale * (P * p[B.chest]));
  out.chest_bone_offset = rotation_distance(R_bone_ref, C_ref->R);
  const bool carried = o.chest_frame == "bone";
  if (!carried && o.chest_frame != "joints") throw std::runtime_error("chest frame " + o.chest_frame + ": joints or bone");
  out.chest_frame = o.chest_frame;
  out.op.torso_reference = true;
  std::array<double, 2> best_bend = {-1.0, -1.0};
  for (std::size_t k = 0; k < b.frames.size(); ++k) {
    b.pose(k, R, p);
    const double t = static_cast<double>(k) * b.frame_time;
    OperatorEvent torso;
    torso.t = t;
    torso.type = OperatorEvent::Type::kTorso;
    const Eigen::Matrix3d R_bone = P * R[B.chest] * P.transpose();
    Pose by_bone;
    by_bone.R = R_bone * R_bone_C;
    by_bone.p = scale * (P * p[B.chest]) + R_bone * p_bone_C;
    const auto C = carried ? std::optional<Pose>() : anatomical_frame(B, P, p, scale);
    torso.torso = C ? *C : by_bone;  // shoulders at one point in this frame: the chest bone carries the frame
    out.chest_drift = std::max(out.chest_drift, rotation_distance(by_bone.R, torso.torso.R));
    // the skeleton's shoulders as measured in this frame: clavicles and a bending spine move
    // them in the chest frame, which fixed calibrated centres would not follow
    torso.has_shoulders = true;
    for (int s = 0; s < 2; ++s) {
      torso.shoulders_C[static_cast<std::size_t>(s)] = torso.torso.R.transpose() * (scale * (P * p[arm[s][0]]) - torso.torso.p);
    }
    out.session.events.push_back(torso);
    for (int s = 0; s < 2; ++s) {
      const Eigen::Vector3d shoulder = scale * (P * p[arm[s][0]]), elbow = scale * (P * p[arm[s][1]]),
                            wrist = scale * (P * p[arm[s][2]]);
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
      if (k == out.reference_frame) {  // the skeleton is rigid: its lengths and the shoulder in the chest frame
        const char* names[3] = {"upper arm", "forearm", "hand"};
        for (int bone = 0; bone < 2; ++bone) {
          const double len = ((bone == 0 ? elbow : wrist) - (bone == 0 ? shoulder : elbow)).norm();
          if (!(len > 1e-4) || !std::isfinite(len)) {
            throw std::runtime_error("the BVH bone from \"" + b.joints[arm[s][bone]].name + "\" (" + names[bone] + ") to \"" +
                                     b.joints[arm[s][bone + 1]].name + "\" (" + names[bone + 1] + ") has length " +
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
      const Eigen::Vector3d z = (elbow - wrist).normalized(), up_arm = (shoulder - elbow).normalized();
      const Eigen::Vector3d yv = z.cross(up_arm);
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

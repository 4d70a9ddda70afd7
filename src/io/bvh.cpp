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
    if (ec != std::errc() || end != tok.data() + tok.size())
      fail(std::string("expected a whole number (") + what + "), got \"" + tok + "\"");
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

/// The HIERARCHY section as it is read: the open joints, what each has declared, the channels so far.
struct HierarchyReader {
  BvhTokens& tk;
  Bvh& b;
  std::vector<int> stack{};  // the open joints
  int channels = 0;
  bool end_site = false;  // inside an End Site's braces
  std::vector<char> has_offset{}, has_channels{};

  /// ROOT or JOINT (tok), its name and opening brace.
  void open_joint(const std::string& tok) {
    if (end_site) tk.fail(tok + " inside an End Site");
    if (tok == "ROOT" && !stack.empty()) tk.fail("ROOT inside another joint");
    if (tok == "JOINT" && stack.empty()) tk.fail("JOINT outside the ROOT");
    if (b.joints.size() >= kMaxBvhJoints) tk.fail("more than " + std::to_string(kMaxBvhJoints) + " joints");
    BvhJoint j;
    j.name = tk.next();
    const bool unnamed = j.name == "{";  // "ROOT {": a joint without a name gets its place as one
    if (j.name.empty()) tk.fail(tok + " without a name");
    if (unnamed) j.name = tok == "ROOT" ? "(root)" : "(joint " + std::to_string(b.joints.size()) + ")";
    j.parent = stack.empty() ? -1 : stack.back();
    if (b.joint_index(j.name) >= 0) tk.fail("a second joint named \"" + j.name + "\"");
    b.joints.push_back(j);
    has_offset.push_back(0);
    has_channels.push_back(0);
    if (!unnamed && tk.next() != "{") tk.fail("expected { after " + j.name);
    stack.push_back(static_cast<int>(b.joints.size()) - 1);
  }

  /// "End Site {".
  void open_end_site() {
    if (stack.empty() || end_site) tk.fail("End Site outside a joint");
    if (tk.next() != "Site") tk.fail("expected End Site");
    if (tk.next() != "{") tk.fail("expected { after End Site");
    end_site = true;
  }

  /// OFFSET x y z: the open joint's, or its End Site's.
  void offset() {
    if (stack.empty()) tk.fail("OFFSET outside a joint");
    Eigen::Vector3d o;
    for (int i = 0; i < 3; ++i) {
      o[i] = tk.number(tk.next(), "OFFSET");
      if (std::abs(o[i]) > kMaxBvhCoordinate)
        tk.fail("an OFFSET of " + std::to_string(o[i]) + " units is not a body's (at most 1e7)");
    }
    if (end_site) {  // the tip of the chain (a head's top, a fingertip)
      b.joints[stack.back()].has_end_site = true;
      b.joints[stack.back()].end_site = o;
    } else {
      if (has_offset[stack.back()]) tk.fail("a second OFFSET for joint \"" + b.joints[stack.back()].name + "\"");
      has_offset[stack.back()] = 1;
      b.joints[stack.back()].offset = o;
    }
  }

  /// CHANNELS n and the n channel names of the open joint.
  void channel_list() {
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
  }

  /// "}": closes the End Site, else the open joint.
  void close() {
    if (end_site) {
      end_site = false;
    } else {
      if (stack.empty()) tk.fail("unbalanced }");
      stack.pop_back();
    }
  }
};

/// The HIERARCHY section, up to and with MOTION, into b's joints; returns the number of channels (> 0).
int read_hierarchy(BvhTokens& tk, Bvh& b) {
  if (tk.next() != "HIERARCHY") tk.fail("expected HIERARCHY");
  HierarchyReader h{tk, b};
  for (std::string tok = tk.next(); tok != "MOTION"; tok = tk.next()) {
    if (tok.empty()) tk.fail("unexpected end of file (no MOTION)");
    if (tok == "ROOT" || tok == "JOINT") {
      h.open_joint(tok);
    } else if (tok == "End") {
      h.open_end_site();
    } else if (tok == "OFFSET") {
      h.offset();
    } else if (tok == "CHANNELS") {
      h.channel_list();
    } else if (tok == "}") {
      h.close();
    } else {
      tk.fail("unexpected \"" + tok + "\"");
    }
  }
  if (!h.stack.empty() || h.end_site) tk.fail("MOTION before the hierarchy's braces are closed");
  if (b.joints.empty()) tk.fail("no ROOT joint");
  if (h.channels == 0) tk.fail("no joint has CHANNELS: the file has no motion");
  return h.channels;
}

/// "Frames: n" and "Frame Time: dt" (into b.frame_time), bounded by what a file of size_bytes can
/// hold; returns the number of frames.
long read_motion_header(BvhTokens& tk, Bvh& b, int channels, std::size_t size_bytes) {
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
  std::string rest;
  tk.rest_of_line(rest);  // the end of the Frame Time line
  if (rest.find_first_not_of(" \t\r") != std::string::npos) tk.fail("unexpected text after Frame Time");
  return frames;
}

/// Whether each channel (in the motion rows' order) is a rotation, bounded as an angle.
std::vector<char> rotation_channels(const Bvh& b, int channels) {
  std::vector<char> rotation_channel(static_cast<std::size_t>(channels), 0);
  for (const auto& j : b.joints) {
    for (std::size_t c = 0; c < j.channels.size(); ++c)
      rotation_channel[static_cast<std::size_t>(j.first_channel) + c] = j.channels[c] >= 3;
  }
  return rotation_channel;
}

/// One motion row (frame number `frame`, on line row_line): exactly `channels` bounded values.
std::vector<double> read_frame_row(const BvhTokens& tk, const std::string& row_text, long row_line, std::size_t frame,
                                   int channels, const std::vector<char>& rotation_channel) {
  std::vector<double> row;
  row.reserve(static_cast<std::size_t>(channels));
  std::size_t p = 0;
  for (;;) {
    p = row_text.find_first_not_of(" \t\r", p);
    if (p == std::string::npos) break;
    const std::size_t e = std::min(row_text.find_first_of(" \t\r", p), row_text.size());
    if (static_cast<int>(row.size()) == channels) {
      tk.fail("frame " + std::to_string(frame) + " has more than the hierarchy's " + std::to_string(channels) + " channel values",
              row_line);
    }
    const double v = tk.number(row_text.substr(p, e - p), "a channel value", row_line);
    const bool rotation = rotation_channel[row.size()] != 0;
    if (std::abs(v) > (rotation ? kMaxBvhAngle : kMaxBvhCoordinate)) {
      tk.fail("frame " + std::to_string(frame) + ", channel " + std::to_string(row.size() + 1) + ": " +
                  (rotation ? "a rotation of " + std::to_string(v) + " degrees (at most 1e5)"
                            : "a position of " + std::to_string(v) + " units (at most 1e7)"),
              row_line);
    }
    row.push_back(v);
    p = e;
  }
  if (static_cast<int>(row.size()) != channels) {
    tk.fail("frame " + std::to_string(frame) + " has " + std::to_string(row.size()) + " values; the hierarchy has " +
                std::to_string(channels) + " channels",
            row_line);
  }
  return row;
}

/// The motion rows into b.frames (blank lines skipped), then nothing but blank lines to the end.
void read_motion(BvhTokens& tk, Bvh& b, int channels, long frames) {
  std::string row_text;
  b.frames.reserve(static_cast<std::size_t>(frames));
  const std::vector<char> rotation_channel = rotation_channels(b, channels);
  while (static_cast<long>(b.frames.size()) < frames) {
    const long row_line = tk.line();
    if (!tk.rest_of_line(row_text)) {
      tk.fail("the file ends after " + std::to_string(b.frames.size()) + " of the " + std::to_string(frames) +
              " frames that Frames: says");
    }
    if (row_text.find_first_not_of(" \t\r") == std::string::npos) continue;
    b.frames.push_back(read_frame_row(tk, row_text, row_line, b.frames.size(), channels, rotation_channel));
  }
  std::string extra;
  for (long extra_line = tk.line(); tk.rest_of_line(extra); extra_line = tk.line()) {
    if (extra.find_first_not_of(" \t\r") != std::string::npos) {
      tk.fail("more frame lines than Frames: " + std::to_string(frames) + " says", extra_line);
    }
  }
}

}  // namespace

Bvh read_bvh(std::istream& in, const std::string& name, std::size_t size_bytes) {
  BvhTokens tk(in, name);
  Bvh b;
  const int channels = read_hierarchy(tk, b);
  const long frames = read_motion_header(tk, b, channels, size_bytes);
  read_motion(tk, b, channels, frames);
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

/// The words of a bone name (after any "prefix:"), in lower case: split at separators, where
/// a small letter meets a capital (LeftArm), before the last capital of a run that a small
/// letter follows (RShoulder) and between letters and digits (Bip01_R_UpperArm: bip 01 r upper arm).
std::vector<std::string> words(const std::string& name) {
  const std::string n = name.substr(name.rfind(':') == std::string::npos ? 0 : name.rfind(':') + 1);
  std::vector<std::string> out;
  std::string w;
  const auto at = [&n](std::size_t i) { return static_cast<unsigned char>(n[i]); };
  for (std::size_t i = 0; i < n.size(); ++i) {
    if (!std::isalnum(at(i))) {
      if (!w.empty()) out.push_back(std::exchange(w, {}));
      continue;
    }
    if (!w.empty()) {
      const bool lower_upper = std::islower(at(i - 1)) && std::isupper(at(i));
      const bool run_end = std::isupper(at(i - 1)) && std::isupper(at(i)) && i + 1 < n.size() && std::islower(at(i + 1));
      const bool digits = (std::isdigit(at(i - 1)) != 0) != (std::isdigit(at(i)) != 0);
      if (lower_upper || run_end || digits) out.push_back(std::exchange(w, {}));
    }
    w += static_cast<char>(std::tolower(at(i)));
  }
  if (!w.empty()) out.push_back(w);
  return out;
}

enum class Role { kNone, kHand, kForearm, kUpperArm, kShoulder, kNeck, kHead, kPelvis, kLeg };

/// What a bone's name says: its side (0 right, 1 left, -1 none), its role, and whether it is
/// a helper (a twist or roll bone, an IK or control target) rather than a limb's own joint.
struct BoneName {
  int side = -1;
  Role role = Role::kNone;
  bool helper = false;
};

bool has(const std::string& s, const char* w) { return s.find(w) != std::string::npos; }

/// The side: a word of its own (r, l, right, left: Bip01_R_UpperArm, UpperArm_R), else right
/// or left anywhere, else an r or l first or last around the role's word (rShldr, lhand).
int side_of(const std::vector<std::string>& ws, const std::string& n, std::size_t at, std::size_t len) {
  for (const auto& w : ws) {
    if (w == "r" || w == "right") return 0;
    if (w == "l" || w == "left") return 1;
  }
  const std::string rest = n.substr(0, at) + "|" + n.substr(at + len);  // the side is in what is left
  if (has(rest, "right")) return 0;
  if (has(rest, "left")) return 1;
  if (rest.front() == 'r' || rest.back() == 'r') return 0;
  if (rest.front() == 'l' || rest.back() == 'l') return 1;
  return -1;
}

BoneName classify(const std::string& name) {
  const std::string n = normalized(name);
  const std::vector<std::string> ws = words(name);
  BoneName out;
  out.helper = has(n, "twist") || has(n, "roll");
  for (const auto& w : ws) out.helper = out.helper || w == "ik" || w == "ctrl" || w == "control" || w == "pole" || w == "target";
  for (const char* finger : {"thumb", "index", "middle", "ring", "pinky", "little", "finger", "carpal"}) {
    if (has(n, finger)) return out;
  }
  if (has(n, "neck")) return {-1, Role::kNeck, out.helper};
  if (has(n, "head")) return {-1, Role::kHead, out.helper};
  static const std::pair<const char*, Role> kRoles[] = {
      {"forearm", Role::kForearm},   {"lowerarm", Role::kForearm}, {"lowarm", Role::kForearm},    {"elbow", Role::kForearm},
      {"hand", Role::kHand},         {"wrist", Role::kHand},       {"upperarm", Role::kUpperArm}, {"uparm", Role::kUpperArm},
      {"shldr", Role::kUpperArm},    {"humerus", Role::kUpperArm}, {"arm", Role::kUpperArm},      {"shoulder", Role::kShoulder},
      {"clavicle", Role::kShoulder}, {"collar", Role::kShoulder},  {"upleg", Role::kLeg},         {"thigh", Role::kLeg},
      {"knee", Role::kLeg},          {"shin", Role::kLeg},         {"calf", Role::kLeg},          {"ankle", Role::kLeg},
      {"foot", Role::kLeg},          {"toe", Role::kLeg},          {"femur", Role::kLeg},         {"tibia", Role::kLeg},
      {"buttock", Role::kLeg},       {"leg", Role::kLeg},          {"pelvis", Role::kPelvis},     {"hips", Role::kPelvis},
      {"hip", Role::kPelvis}};
  for (const auto& [word, role] : kRoles) {
    const auto at = n.find(word);
    if (at == std::string::npos) continue;
    out.side = side_of(ws, n, at, std::strlen(word));
    out.role = role == Role::kPelvis && out.side >= 0 && std::strcmp(word, "hip") == 0 ? Role::kLeg : role;  // LeftHip, LHipJoint
    return out;
  }
  return out;
}

bool descends(const Bvh& b, int j, int ancestor) {
  for (int k = b.joints[j].parent; k >= 0; k = b.joints[k].parent) {
    if (k == ancestor) return true;
  }
  return false;
}

bool at_or_under(const Bvh& b, int j, int ancestor) { return j == ancestor || descends(b, j, ancestor); }

int by_name(const Bvh& b, const std::string& name, const char* what) {
  const int i = b.joint_index(name);
  if (i < 0) throw std::runtime_error("the BVH skeleton has no joint \"" + name + "\" (the " + what + " given)");
  return i;
}

/// The upper-arm joint above a forearm (the shoulder centre the arm turns about): past any
/// twist or roll bones above the elbow, the topmost of the bones named like an upper arm
/// (a bend bone above its twist bone: rShldrBend, not rShldrTwist) up to the collar; without
/// such a name, the elbow's own parent (RightCollar/RightShoulder/RightElbow: RightShoulder).
int upper_arm_above(const Bvh& b, int forearm, int side) {
  int first = b.joints[forearm].parent;
  while (first >= 0 && b.joints[first].parent >= 0 && classify(b.joints[first].name).helper) first = b.joints[first].parent;
  int named = -1;
  for (int k = first; k >= 0; k = b.joints[k].parent) {
    const BoneName c = classify(b.joints[k].name);
    if (c.role == Role::kShoulder || c.role == Role::kNeck || c.role == Role::kHead || c.role == Role::kPelvis) break;
    if (c.role == Role::kUpperArm && (c.side == side || c.side < 0)) {
      named = k;  // keep going: a bend bone above a twist bone
    } else if (named >= 0 || !c.helper) {
      break;
    }
  }
  return named >= 0 ? named : first;
}

/// One arm's bones: the hand by name, then its forearm and upper arm up the hierarchy.
void find_arm(const Bvh& b, int s, BvhBones& out) {
  const char* side = s == 0 ? "right" : "left";
  int hand = -1;
  for (std::size_t j = 0; j < b.joints.size() && hand < 0; ++j) {
    const BoneName c = classify(b.joints[j].name);
    if (c.side == s && c.role == Role::kHand && !c.helper) hand = static_cast<int>(j);
  }
  if (hand < 0) {
    throw std::runtime_error(std::string("the BVH skeleton has no ") + side + " hand: looked for " + side +
                             "-side bones named like Hand or Wrist (RightHand, Hand_R, rHand, mixamorig:RightHand, "
                             "RightWrist, Bip01_R_Hand); name it with --" +
                             side + "-hand");
  }
  // the forearm: the ancestor nearest the root named like one, not a twist bone (a twist bone
  // between keeps the name), else the hand's parent; the upper arm: upper_arm_above
  int forearm = -1;
  for (int k = b.joints[hand].parent; k >= 0; k = b.joints[k].parent) {
    const BoneName c = classify(b.joints[k].name);
    if (c.role == Role::kForearm && !c.helper && (c.side == s || c.side < 0)) forearm = k;
  }
  if (forearm < 0) forearm = b.joints[hand].parent;
  const int upper = forearm < 0 ? -1 : upper_arm_above(b, forearm, s);
  if (forearm < 0 || upper < 0) {
    throw std::runtime_error(std::string("the BVH skeleton's ") + side + " hand \"" + b.joints[hand].name +
                             "\" has no forearm and upper arm above it");
  }
  out.hand[s] = hand;
  out.forearm[s] = forearm;
  out.upper_arm[s] = upper;
}

/// Every joint's bone length [file units]: its OFFSET, or its position channels where it has
/// them (at frame k), so the same whatever the pose. The root has none.
std::vector<double> bone_lengths(const Bvh& b, std::size_t k) {
  std::vector<double> len(b.joints.size(), 0.0);
  for (std::size_t j = 0; j < b.joints.size(); ++j) {
    const BvhJoint& J = b.joints[j];
    if (J.parent < 0) continue;
    Eigen::Vector3d t = J.offset;
    for (std::size_t c = 0; c < J.channels.size(); ++c) {
      if (J.channels[c] < 3 && k < b.frames.size()) t[J.channels[c]] = b.frames[k][static_cast<std::size_t>(J.first_channel) + c];
    }
    len[j] = t.norm();
  }
  return len;
}

/// The length along the bones from an ancestor down to a joint [file units].
double chain(const Bvh& b, const std::vector<double>& len, int from, int to) {
  double l = 0.0;
  for (int j = to; j >= 0 && j != from; j = b.joints[j].parent) l += len[static_cast<std::size_t>(j)];
  return l;
}

double tip(const Bvh& b, int j) { return b.joints[j].has_end_site ? b.joints[j].end_site.norm() : 0.0; }

/// The path's joint (root to chest, marked in on_path) where joint j's branch leaves it.
int branch_point(const Bvh& b, const std::vector<char>& on_path, int j) {
  while (j >= 0 && !on_path[static_cast<std::size_t>(j)]) j = b.joints[j].parent;
  return j;
}

/// The pelvis: the joint where the legs and the spine branch, on the path from the root to
/// the chest (a ground-projection root above it, a Biped's Spine carrying the thighs). The
/// legs by name (UpLeg, Thigh, Leg, Knee, Foot, Toe, LeftHip, ... not IK targets); else by
/// structure (a branch of two or more bones, at least 0.7 of the arm long); without legs the
/// path's joint named like the hips or pelvis; else the root's child when both carry
/// positions (a floor root above the hips); else the root.
int find_pelvis(const Bvh& b, int chest, int upper_arm, int hand, const std::vector<double>& len) {
  std::vector<char> on_path(b.joints.size(), 0);
  std::vector<int> path;
  for (int j = chest; j >= 0; j = b.joints[j].parent) {
    path.insert(path.begin(), j);
    on_path[static_cast<std::size_t>(j)] = 1;
  }
  auto depth = [&path](int j) { return static_cast<int>(std::find(path.begin(), path.end(), j) - path.begin()); };
  const double arm = chain(b, len, upper_arm, hand);
  std::vector<BoneName> names;
  for (const auto& J : b.joints) names.push_back(classify(J.name));
  int by_name = -1, by_structure = -1;
  for (std::size_t i = 0; i < b.joints.size(); ++i) {
    const int j = static_cast<int>(i);
    if (on_path[i] || descends(b, j, chest)) continue;
    const int at = branch_point(b, on_path, j);
    if (at < 0 || at == chest) continue;
    bool helper = false;
    int bones = 0;
    for (int k = j; k != at; k = b.joints[k].parent, ++bones) helper = helper || names[static_cast<std::size_t>(k)].helper;
    if (helper) continue;
    if (names[i].role == Role::kLeg && (by_name < 0 || depth(at) > depth(by_name))) by_name = at;
    const bool leg_like = bones >= 2 && chain(b, len, at, j) + tip(b, j) >= 0.7 * arm;
    if (leg_like && (by_structure < 0 || depth(at) > depth(by_structure))) by_structure = at;
  }
  if (by_name >= 0) return by_name;
  if (by_structure >= 0) return by_structure;
  for (std::size_t d = path.size() - 1; d-- > 0;) {
    if (names[static_cast<std::size_t>(path[d])].role == Role::kPelvis) return path[d];
  }
  auto positions = [&b](int j) {
    return std::any_of(b.joints[j].channels.begin(), b.joints[j].channels.end(), [](int c) { return c < 3; });
  };
  return path.size() > 2 && positions(path[0]) && positions(path[1]) ? path[1] : path[0];
}

/// The neck and the head above the chest, not in an arm: by name (the neck may be the chest
/// itself, as in Biped, whose clavicles hang from its Neck); else the neck is the chest's one
/// child that leads to neither arm (to the head, if there is one).
void find_neck_and_head(const Bvh& b, BvhBones& out) {
  auto in_arm = [&](int j) {
    return at_or_under(b, j, out.upper_arm[0]) || at_or_under(b, j, out.upper_arm[1]) ||
           (out.collar[0] >= 0 && at_or_under(b, j, out.collar[0])) || (out.collar[1] >= 0 && at_or_under(b, j, out.collar[1]));
  };
  for (std::size_t i = 0; i < b.joints.size(); ++i) {
    const int j = static_cast<int>(i);
    const BoneName c = classify(b.joints[i].name);
    if (c.helper || !at_or_under(b, j, out.chest) || in_arm(j)) continue;
    if (c.role == Role::kNeck && out.neck < 0) out.neck = j;
    if (c.role == Role::kHead && out.head < 0 && j != out.chest) out.head = j;
  }
  if (out.neck >= 0) return;
  std::vector<int> others;
  for (std::size_t i = 0; i < b.joints.size(); ++i) {
    const int j = static_cast<int>(i);
    if (b.joints[i].parent != out.chest || in_arm(j) || descends(b, out.upper_arm[0], j) || descends(b, out.upper_arm[1], j))
      continue;
    if (out.head < 0 || at_or_under(b, out.head, j)) others.push_back(j);
  }
  if (others.size() == 1) out.neck = others.front();
}

/// What was taken for each role, for the import's output and --report: the roles (root when
/// it is not the pelvis, pelvis, spine, chest, neck, head; per side collar, shoulder, elbow,
/// wrist), then the same under their earlier names (hips, *_upper_arm, *_forearm, *_hand).
void list_roles(const Bvh& b, BvhBones& out) {
  auto name = [&b](int j) { return b.joints[j].name; };
  const char* side[2] = {"right", "left"};
  if (out.root != out.hips) out.matched.push_back({"root", name(out.root)});
  out.matched.push_back({"pelvis", name(out.hips)});
  std::string spine;
  for (int j : out.spine) {
    if (!spine.empty()) spine += ' ';
    spine += name(j);
  }
  if (!spine.empty()) out.matched.push_back({"spine", spine});
  out.matched.push_back({"chest", name(out.chest)});
  if (out.neck >= 0) out.matched.push_back({"neck", name(out.neck)});
  if (out.head >= 0) out.matched.push_back({"head", name(out.head)});
  for (int s = 0; s < 2; ++s) {
    const std::string sd = side[s];
    if (out.collar[s] >= 0) out.matched.push_back({sd + "_collar", name(out.collar[s])});
    out.matched.push_back({sd + "_shoulder", name(out.upper_arm[s])});
    out.matched.push_back({sd + "_elbow", name(out.forearm[s])});
    out.matched.push_back({sd + "_wrist", name(out.hand[s])});
  }
  out.matched.push_back({"hips", name(out.hips)});
  for (int s = 0; s < 2; ++s) {
    out.matched.push_back({std::string(side[s]) + "_upper_arm", name(out.upper_arm[s])});
    out.matched.push_back({std::string(side[s]) + "_forearm", name(out.forearm[s])});
    out.matched.push_back({std::string(side[s]) + "_hand", name(out.hand[s])});
  }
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
  if (!o.chest.empty()) {
    out.chest = by_name(b, o.chest, "chest");
  } else {  // where the two arms meet
    for (int k = b.joints[out.upper_arm[0]].parent; k >= 0 && out.chest < 0; k = b.joints[k].parent) {
      if (descends(b, out.upper_arm[1], k)) out.chest = k;
    }
    if (out.chest < 0) throw std::runtime_error("the BVH skeleton's arms do not meet in one body (no common chest bone)");
  }
  for (int s = 0; s < 2; ++s) {  // a bone of this arm's own between the chest and the upper arm
    const int c = b.joints[out.upper_arm[s]].parent;
    if (c >= 0 && c != out.chest && descends(b, c, out.chest) && !descends(b, out.upper_arm[1 - s], c)) out.collar[s] = c;
  }
  const long n = static_cast<long>(b.frames.size());
  const long k = o.reference_frame < 0 ? n + o.reference_frame : o.reference_frame;
  const std::vector<double> len = bone_lengths(b, k >= 0 && k < n ? static_cast<std::size_t>(k) : 0);
  out.root = 0;
  out.hips = find_pelvis(b, out.chest, out.upper_arm[0], out.hand[0], len);
  for (int j = out.chest; j >= 0 && j != out.hips; j = b.joints[j].parent) out.spine.insert(out.spine.begin(), j);
  find_neck_and_head(b, out);
  list_roles(b, out);
  return out;
}

BvhUnits bvh_units(const Bvh& b, const BvhBones& B, std::size_t k) {
  // bone lengths, not positions: the same in every pose (a sitting first frame, a rest pose
  // lying down), and from the pelvis, not from a root on the floor below it
  const std::vector<double> len = bone_lengths(b, k);
  double arm = 0.0;
  for (int s = 0; s < 2; ++s) arm = std::max(arm, chain(b, len, B.upper_arm[s], B.hand[s]));
  double legs = 0.0, top = 0.0;  // pelvis to the farthest foot; pelvis to the head's top
  for (std::size_t i = 0; i < b.joints.size(); ++i) {
    const int j = static_cast<int>(i);
    if (!descends(b, j, B.hips)) continue;
    if (B.head >= 0 && at_or_under(b, j, B.head)) top = std::max(top, chain(b, len, B.hips, j) + tip(b, j));
    if (at_or_under(b, j, B.chest) || descends(b, B.chest, j)) continue;  // the spine and above
    legs = std::max(legs, chain(b, len, B.hips, j) + tip(b, j));
  }
  const double height = legs > 0 && top > 0 ? legs + top : 0.0;
  static const std::pair<const char*, double> kUnits[] = {
      {"m", 1.0}, {"cm", 0.01}, {"mm", 0.001}, {"inch", 0.0254}, {"CMU", 0.056444}};
  char buf[160];
  for (const auto& [name, scale] : kUnits) {
    if (height * scale >= 1.4 && height * scale <= 2.1) {
      std::snprintf(buf, sizeof buf, "bone lengths: height %.2f m along the bones (legs %.2f m, pelvis to the head's top %.2f m)",
                    height * scale, legs * scale, top * scale);
      return {scale, name, buf};
    }
  }
  for (const auto& [name, scale] : kUnits) {
    if (arm * scale >= 0.4 && arm * scale <= 0.8) {
      std::snprintf(buf, sizeof buf, "bone lengths: arm %.2f m from shoulder to wrist (%s)", arm * scale,
                    height > 0 ? "the height made a person in no unit" : "no legs and head to measure a height");
      return {scale, name, buf};
    }
  }
  if (height > 0) {
    std::snprintf(buf, sizeof buf, "%.4g units tall along the bones and %.4g from shoulder to wrist", height, arm);
  } else {
    std::snprintf(buf, sizeof buf, "%.4g units from shoulder to wrist", arm);
  }
  throw std::runtime_error(std::string("cannot tell the BVH file's units: the skeleton is ") + buf +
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

/// The anatomical chest frame of a pose (ulna axes, metres): up from the pelvis to the neck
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
  static const std::pair<const char*, Eigen::Vector3d> kAxes[] = {{"+y", {0, 1, 0}},  {"+z", {0, 0, 1}},  {"+x", {1, 0, 0}},
                                                                  {"-y", {0, -1, 0}}, {"-z", {0, 0, -1}}, {"-x", {-1, 0, 0}}};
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

/// The clip's frame that calibrates (o.reference_frame, counted from the end when negative), after
/// the clip is checked to fit a session.
std::size_t reference_frame(const Bvh& b, const BvhImportOptions& o) {
  if (b.frames.empty()) throw std::runtime_error("the BVH clip has no frames");
  if (3 * b.frames.size() > kMaxSessionEvents) {  // a torso and two tracker samples per frame
    throw std::runtime_error("the BVH clip has " + std::to_string(b.frames.size()) + " frames; a session holds at most " +
                             std::to_string(kMaxSessionEvents / 3) + " (cut the clip)");
  }
  const long n = static_cast<long>(b.frames.size());
  const long kref = o.reference_frame < 0 ? n + o.reference_frame : o.reference_frame;
  if (kref < 0 || kref >= n) {
    throw std::runtime_error("reference frame " + std::to_string(o.reference_frame) + ": the clip has " + std::to_string(n) +
                             " frames");
  }
  return static_cast<std::size_t>(kref);
}

/// What every frame's events are made from: the skeleton, its axes and units, and the anatomical
/// chest frame held in the chest bone's frame at the reference frame (R_bone_C, p_bone_C).
struct ClipSkeleton {
  const Bvh& b;
  const BvhBones& B;
  double scale;
  std::array<std::array<int, 3>, 2> arm;                   // upper arm, forearm, hand joints; right, left
  Eigen::Matrix3d P;                                       // BVH axes to ulna's
  Eigen::Matrix3d R_bone_C = Eigen::Matrix3d::Identity();  // set by hold_chest_in_bone
  Eigen::Vector3d p_bone_C = Eigen::Vector3d::Zero();
  bool carried = false;  // the chest bone carries the frame in every frame (--chest-frame bone)
};

/// The anatomical chest frame at the reference frame, in the chest bone's frame (into c), and how
/// far the bone's axes are from it (into out).
void hold_chest_in_bone(ClipSkeleton& c, BvhImport& out) {
  std::vector<Eigen::Matrix3d> R;
  std::vector<Eigen::Vector3d> p;
  // the anatomical chest frame, from where the joints are: up along the spine (hips to neck,
  // else to the chest), left along the shoulder line, forward their cross product, at the
  // shoulders' midpoint; at the reference frame it is also held in the chest bone's frame
  // (for --chest-frame bone, and to report how far the bone's axes are from it)
  c.b.pose(out.reference_frame, R, p);
  const auto C_ref = anatomical_frame(c.B, c.P, p, c.scale);
  if (!C_ref) throw std::runtime_error("the BVH skeleton's shoulders are not apart at the reference frame");
  out.R_WC_reference = C_ref->R;
  const Eigen::Matrix3d R_bone_ref = c.P * R[c.B.chest] * c.P.transpose();
  c.R_bone_C = R_bone_ref.transpose() * C_ref->R;  // the anatomical frame in the chest bone's
  c.p_bone_C = R_bone_ref.transpose() * (C_ref->p - c.scale * (c.P * p[c.B.chest]));
  out.chest_bone_offset = rotation_distance(R_bone_ref, C_ref->R);
}

/// A frame's torso sample (at time t, from the pose R, p), with the shoulders where the skeleton
/// has them; chest_drift grows to the angle between the anatomical and the bone-carried frame.
OperatorEvent torso_event(const ClipSkeleton& c, double t, const std::vector<Eigen::Matrix3d>& R,
                          const std::vector<Eigen::Vector3d>& p, double& chest_drift) {
  OperatorEvent torso;
  torso.t = t;
  torso.type = OperatorEvent::Type::kTorso;
  const Eigen::Matrix3d R_bone = c.P * R[c.B.chest] * c.P.transpose();
  Pose by_bone;
  by_bone.R = R_bone * c.R_bone_C;
  by_bone.p = c.scale * (c.P * p[c.B.chest]) + R_bone * c.p_bone_C;
  const auto C = c.carried ? std::optional<Pose>() : anatomical_frame(c.B, c.P, p, c.scale);
  torso.torso = C ? *C : by_bone;  // shoulders at one point in this frame: the chest bone carries the frame
  chest_drift = std::max(chest_drift, rotation_distance(by_bone.R, torso.torso.R));
  // the skeleton's shoulders as measured in this frame: clavicles and a bending spine move
  // them in the chest frame, which fixed calibrated centres would not follow
  torso.has_shoulders = true;
  for (int s = 0; s < 2; ++s) {
    torso.shoulders_C[static_cast<std::size_t>(s)] =
        torso.torso.R.transpose() * (c.scale * (c.P * p[c.arm[s][0]]) - torso.torso.p);
  }
  return torso;
}

/// One arm's joints in a frame, in metres and ulna's axes.
struct ArmPoints {
  Eigen::Vector3d shoulder, elbow, wrist;
};

/// Side s's rigid lengths and the shoulder in the chest frame, from the reference frame (R_ST: the
/// tracker's orientation; torso: the chest frame), after its bones are checked to be an arm's.
void calibrate_arm_at_reference(const ClipSkeleton& c, int s, const ArmPoints& q, const Eigen::Matrix3d& R_ST, const Pose& torso,
                                op::OperatorArm& a) {
  const Eigen::Vector3d &shoulder = q.shoulder, &elbow = q.elbow, &wrist = q.wrist;
  const char* names[3] = {"upper arm", "forearm", "hand"};
  for (int bone = 0; bone < 2; ++bone) {
    const double len = ((bone == 0 ? elbow : wrist) - (bone == 0 ? shoulder : elbow)).norm();
    if (!(len > 1e-4) || !std::isfinite(len)) {
      throw std::runtime_error("the BVH bone from \"" + c.b.joints[c.arm[s][bone]].name + "\" (" + names[bone] + ") to \"" +
                               c.b.joints[c.arm[s][bone + 1]].name + "\" (" + names[bone + 1] + ") has length " +
                               std::to_string(len) + " m: not an arm (check the bone names and --scale)");
    }
  }
  a.upper_arm = (elbow - shoulder).norm();
  a.p_TE = R_ST.transpose() * (elbow - wrist);
  a.axis_T = a.p_TE.normalized();
  a.p_CS = torso.R.transpose() * (shoulder - torso.p);
}

/// Frame k's tracker samples of both arms (into out.session, after the torso sample), the arms'
/// calibration at the reference frame, and the forearm roll zero from the frame with the most bend.
void arm_events(const ClipSkeleton& c, std::size_t k, double t, const std::vector<Eigen::Matrix3d>& R,
                const std::vector<Eigen::Vector3d>& p, const OperatorEvent& torso, std::array<double, 2>& best_bend,
                BvhImport& out) {
  for (int s = 0; s < 2; ++s) {
    const ArmPoints q{c.scale * (c.P * p[c.arm[s][0]]), c.scale * (c.P * p[c.arm[s][1]]), c.scale * (c.P * p[c.arm[s][2]])};
    const Eigen::Vector3d &shoulder = q.shoulder, &elbow = q.elbow, &wrist = q.wrist;
    // the tracker: the forearm bone's frame, on the wrist
    OperatorEvent e;
    e.t = t;
    e.side = s;
    e.type = OperatorEvent::Type::kTracker;
    e.world = true;
    e.tracker.t = t;
    e.tracker.X_ST.R = c.P * R[c.arm[s][1]] * c.P.transpose();
    e.tracker.X_ST.p = wrist;
    out.session.events.push_back(e);
    op::OperatorArm& a = out.op.arms[s];
    // the skeleton is rigid: its lengths and the shoulder in the chest frame
    if (k == out.reference_frame) calibrate_arm_at_reference(c, s, q, e.tracker.X_ST.R, torso.torso, a);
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

}  // namespace

BvhImport import_bvh(const Bvh& b, const BvhImportOptions& o) {
  const std::size_t kref = reference_frame(b, o);
  BvhImport out;
  out.bones = find_bones(b, o);
  out.reference_frame = kref;
  check_arm_bones(b, out.bones, out.reference_frame);
  out.units = o.scale > 0 ? BvhUnits{o.scale, "given", "--scale"} : bvh_units(b, out.bones, out.reference_frame);
  const BvhBones& B = out.bones;
  out.up = file_up(b, B, o.up);
  ClipSkeleton c{b,
                 B,
                 out.units.scale,
                 {{{B.upper_arm[0], B.forearm[0], B.hand[0]}, {B.upper_arm[1], B.forearm[1], B.hand[1]}}},
                 bvh_to_ulna(b, B.upper_arm[0], B.upper_arm[1], out.reference_frame, out.up.axis)};
  hold_chest_in_bone(c, out);
  c.carried = o.chest_frame == "bone";
  if (!c.carried && o.chest_frame != "joints") throw std::runtime_error("chest frame " + o.chest_frame + ": joints or bone");
  out.chest_frame = o.chest_frame;
  out.op.torso_reference = true;
  std::array<double, 2> best_bend = {-1.0, -1.0};
  std::vector<Eigen::Matrix3d> R;
  std::vector<Eigen::Vector3d> p;
  for (std::size_t k = 0; k < b.frames.size(); ++k) {
    b.pose(k, R, p);
    const double t = static_cast<double>(k) * b.frame_time;
    const OperatorEvent torso = torso_event(c, t, R, p, out.chest_drift);
    out.session.events.push_back(torso);
    arm_events(c, k, t, R, p, torso, best_bend, out);
  }
  return out;
}

}  // namespace ulna::io

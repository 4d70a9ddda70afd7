#include "dds/convert.hpp"

#include <Eigen/Geometry>

#include <algorithm>

namespace ulna::dds {

msg::Pose to_msg(const Pose& X) {
  const Eigen::Quaterniond q(X.R);
  msg::Pose m;
  m.qw(q.w());
  m.qx(q.x());
  m.qy(q.y());
  m.qz(q.z());
  m.px(X.p.x());
  m.py(X.p.y());
  m.pz(X.p.z());
  return m;
}

Pose from_msg(const msg::Pose& m) {
  Pose X;
  Eigen::Quaterniond q(m.qw(), m.qx(), m.qy(), m.qz());
  const double n = q.norm();
  if (n > 0.0) q.coeffs() /= n;  // n == 0 or NaN leaves garbage for the validator to reject
  X.R = q.toRotationMatrix();
  X.p = {m.px(), m.py(), m.pz()};
  return X;
}

msg::TrackerSample to_msg(const TrackerSample& s, int side, std::uint64_t seq, std::int64_t stamp_ns) {
  msg::TrackerSample m;
  m.seq(seq);
  m.t_s(s.t);
  m.stamp_ns(stamp_ns);
  m.side(static_cast<std::uint8_t>(side));
  m.X_ST(to_msg(s.X_ST));
  return m;
}

TrackerSample from_msg(const msg::TrackerSample& m) {
  TrackerSample s;
  s.t = m.t_s();
  s.X_ST = from_msg(m.X_ST());
  return s;
}

msg::GloveSample to_msg(const GloveSample& s, int side, std::uint64_t seq, std::int64_t stamp_ns) {
  msg::GloveSample m;
  m.seq(seq);
  m.t_s(s.t);
  m.stamp_ns(stamp_ns);
  m.side(static_cast<std::uint8_t>(side));
  m.wrist_pitch(s.wrist_pitch);
  m.wrist_yaw(s.wrist_yaw);
  for (int i = 0; i < kHandJoints; ++i) m.hand()[i] = s.hand[i];
  return m;
}

GloveSample from_msg(const msg::GloveSample& m) {
  GloveSample s;
  s.t = m.t_s();
  s.wrist_pitch = m.wrist_pitch();
  s.wrist_yaw = m.wrist_yaw();
  for (int i = 0; i < kHandJoints; ++i) s.hand[i] = m.hand()[i];
  return s;
}

CommandView command_view(const msg::JointCommand& m) {
  return {m.seq(),
          m.t_s(),
          m.stamp_ns(),
          m.mode(),
          m.state_seq(),
          m.q().data(),
          static_cast<std::uint32_t>(m.q().size()),
          m.tau().data(),
          static_cast<std::uint32_t>(m.tau().size())};
}

void sign(const CommandKey& key, msg::JointCommand& m) {
  const HmacTag tag = sign(key, command_view(m));
  std::copy(tag.begin(), tag.end(), m.hmac().begin());
}

Verdict verify(CommandVerifier& gate, const msg::JointCommand& m) {
  HmacTag tag;
  std::copy(m.hmac().begin(), m.hmac().end(), tag.begin());
  return gate.verify(command_view(m), tag);
}

}  // namespace ulna::dds

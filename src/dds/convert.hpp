// ulna — conversions between ulna's in-process types and the DDS messages (idl/ulna_msgs.idl).
#pragma once

#include "dds/command_auth.hpp"
#include "ulna/operator_input.hpp"
#include "ulna_msgs.h"

namespace ulna::dds {

msg::Pose to_msg(const Pose& X);
Pose from_msg(const msg::Pose& m);  // normalises the quaternion; NaN stays NaN (validated later)

msg::TrackerSample to_msg(const TrackerSample& s, int side, std::uint64_t seq, std::int64_t stamp_ns);
TrackerSample from_msg(const msg::TrackerSample& m);

msg::GloveSample to_msg(const GloveSample& s, int side, std::uint64_t seq, std::int64_t stamp_ns);
GloveSample from_msg(const msg::GloveSample& m);

/// What the tag of a joint command covers (views into `m`, valid while it lives).
CommandView command_view(const msg::JointCommand& m);
/// Signs `m` in place: its hmac field gets the tag of its current contents.
void sign(const CommandKey& key, msg::JointCommand& m);
/// The robot's gate on one received command.
Verdict verify(CommandVerifier& gate, const msg::JointCommand& m);

}  // namespace ulna::dds

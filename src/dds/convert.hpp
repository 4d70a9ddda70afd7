// ulna — conversions between ulna's in-process types and the DDS messages (idl/ulna_msgs.idl).
#pragma once

#include "ulna/operator_input.hpp"
#include "ulna_msgs.h"

namespace ulna::dds {

msg::Pose to_msg(const Pose& X);
Pose from_msg(const msg::Pose& m);  // normalises the quaternion; NaN stays NaN (validated later)

msg::TrackerSample to_msg(const TrackerSample& s, int side, std::uint64_t seq, std::int64_t stamp_ns);
TrackerSample from_msg(const msg::TrackerSample& m);

msg::GloveSample to_msg(const GloveSample& s, int side, std::uint64_t seq, std::int64_t stamp_ns);
GloveSample from_msg(const msg::GloveSample& m);

}  // namespace ulna::dds

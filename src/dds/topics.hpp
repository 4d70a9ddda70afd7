// ulna — DDS topic names and QoS. Topic names carry ROS 2's "rt/" prefix and the types
// are generated with fastddsgen -typeros2, so `ros2 topic echo` could see them given the
// matching .msg definitions (not shipped; see docs/distributed.md).
#pragma once

#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>

namespace ulna::dds {

inline constexpr const char* kTopicTracker = "rt/ulna/operator/tracker";   // TrackerSample, both arms
inline constexpr const char* kTopicGlove = "rt/ulna/operator/glove";       // GloveSample, both hands
inline constexpr const char* kTopicCommand = "rt/ulna/control/command";    // JointCommand (signed)
inline constexpr const char* kTopicState = "rt/ulna/robot/state";          // RobotState
inline constexpr const char* kTopicGeometry = "rt/ulna/geometry/result";   // GeometryResult
inline constexpr const char* kTopicFeedback = "rt/ulna/control/feedback";  // ForceFeedback
inline constexpr const char* kTopicEvents = "rt/ulna/events";              // Event

/// Seconds as a Fast DDS duration (QoS periods, wait timeouts).
eprosima::fastrtps::Duration_t to_duration(double seconds);

/// Streams: best effort, keep last 1 (a late sample is worth nothing), a deadline of
/// `period_s` so a missing publisher is noticed by the DDS layer, automatic liveliness with
/// a lease of `lease_s`.
eprosima::fastdds::dds::DataWriterQos stream_writer_qos(double period_s, double lease_s);
/// `depth` > 1 for a reader that takes several instances per wake-up (both arms on one
/// topic) or must not drop samples that did arrive (the recorder).
eprosima::fastdds::dds::DataReaderQos stream_reader_qos(double period_s, double lease_s, int depth = 1);

/// Events and configuration: reliable, transient-local, keep last `depth`.
eprosima::fastdds::dds::DataWriterQos reliable_writer_qos(int depth = 64);
eprosima::fastdds::dds::DataReaderQos reliable_reader_qos(int depth = 64);

}  // namespace ulna::dds

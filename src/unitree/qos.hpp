// ulna — the QoS of every endpoint ulna opens on Unitree's topics, in one place (docs/unitree.md,
// "QoS"). Unitree's side uses Cyclone DDS's defaults: reliable writers, best-effort readers, both
// volatile. A reliable volatile writer matches either kind of reader; a best-effort volatile
// reader matches either kind of writer.
#pragma once

#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>

namespace ulna::unitree {

namespace fd = eprosima::fastdds::dds;

/// `q` made volatile, keep-last `depth`, of the given reliability (a DataWriterQos or a
/// DataReaderQos: the three policies are the same on both).
template <class Qos>
Qos volatile_qos(Qos q, fd::ReliabilityQosPolicyKind reliability, int depth) {
  q.reliability().kind = reliability;
  q.durability().kind = fd::VOLATILE_DURABILITY_QOS;
  q.history().kind = fd::KEEP_LAST_HISTORY_QOS;
  q.history().depth = depth;
  return q;
}
inline fd::DataWriterQos volatile_writer_qos(fd::ReliabilityQosPolicyKind reliability, int depth) {
  return volatile_qos(fd::DATAWRITER_QOS_DEFAULT, reliability, depth);
}
inline fd::DataReaderQos volatile_reader_qos(fd::ReliabilityQosPolicyKind reliability, int depth) {
  return volatile_qos(fd::DATAREADER_QOS_DEFAULT, reliability, depth);
}

/// The command writers (rt/lowcmd, rt/arm_sdk, the hands'): reliable, as Unitree's own.
inline fd::DataWriterQos command_qos() { return volatile_writer_qos(fd::RELIABLE_RELIABILITY_QOS, 4); }
/// The state readers (rt/lowstate, the hands'): best effort, as every Unitree client's (the
/// SDK's ChannelSubscriber): it matches a reliable writer and a best-effort one alike, a reliable
/// reader only the former. A late state is worth nothing to a 500 Hz loop anyway.
inline fd::DataReaderQos state_qos(int depth = 32) { return volatile_reader_qos(fd::BEST_EFFORT_RELIABILITY_QOS, depth); }
/// The watch on a command topic ulna writes (another writer there is an alarm): best effort, the
/// newest few (only who wrote matters).
inline fd::DataReaderQos watch_qos() { return state_qos(8); }
/// The motion switcher's request/response API: reliable and volatile both ways. Cyclone DDS's
/// default writer (Unitree's SDK) is reliable, and a Fast DDS best-effort reader was measured to
/// receive nothing from it.
inline fd::DataWriterQos api_writer_qos() { return volatile_writer_qos(fd::RELIABLE_RELIABILITY_QOS, 8); }
inline fd::DataReaderQos api_reader_qos() { return volatile_reader_qos(fd::RELIABLE_RELIABILITY_QOS, 16); }

}  // namespace ulna::unitree

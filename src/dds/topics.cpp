#include "dds/topics.hpp"

#include <cmath>

namespace ulna::dds {
namespace fd = eprosima::fastdds::dds;
namespace {

template <class Qos>
void stream(Qos& q, double period_s, double lease_s) {
  q.reliability().kind = fd::BEST_EFFORT_RELIABILITY_QOS;
  q.durability().kind = fd::VOLATILE_DURABILITY_QOS;
  q.history().kind = fd::KEEP_LAST_HISTORY_QOS;
  q.history().depth = 1;
  q.deadline().period = to_duration(period_s);
  q.liveliness().kind = fd::AUTOMATIC_LIVELINESS_QOS;
  q.liveliness().lease_duration = to_duration(lease_s);
}

template <class Qos>
void reliable(Qos& q, int depth) {
  // no data sharing: with it, a late-joining reader of this transient-local history sometimes
  // never got it (an operator waiting 30 s for the control node's "engaged", 2 runs in 6)
  q.data_sharing().off();
  q.reliability().kind = fd::RELIABLE_RELIABILITY_QOS;
  q.durability().kind = fd::TRANSIENT_LOCAL_DURABILITY_QOS;
  q.history().kind = fd::KEEP_LAST_HISTORY_QOS;
  q.history().depth = depth;
}

}  // namespace

eprosima::fastrtps::Duration_t to_duration(double s) {
  const auto sec = static_cast<std::int32_t>(std::floor(s));
  return {sec, static_cast<std::uint32_t>(std::lround((s - sec) * 1e9))};
}

fd::DataWriterQos stream_writer_qos(double period_s, double lease_s) {
  fd::DataWriterQos q = fd::DATAWRITER_QOS_DEFAULT;
  stream(q, period_s, lease_s);
  q.liveliness().announcement_period = to_duration(lease_s / 3.0);
  return q;
}
fd::DataReaderQos stream_reader_qos(double period_s, double lease_s, int depth) {
  fd::DataReaderQos q = fd::DATAREADER_QOS_DEFAULT;
  stream(q, period_s, lease_s);
  q.history().depth = depth;
  return q;
}
fd::DataWriterQos reliable_writer_qos(int depth) {
  fd::DataWriterQos q = fd::DATAWRITER_QOS_DEFAULT;
  reliable(q, depth);
  // a lost event is repaired after a heartbeat: 20 ms, not Fast DDS's default 3 s (on a
  // lossy link an operator's end event repaired at 100 ms rounds could arrive after the
  // controller's 0.5 s stale-input stop)
  q.reliable_writer_qos().times.heartbeatPeriod = to_duration(0.02);
  return q;
}
fd::DataReaderQos reliable_reader_qos(int depth) {
  fd::DataReaderQos q = fd::DATAREADER_QOS_DEFAULT;
  reliable(q, depth);
  return q;
}

}  // namespace ulna::dds

// ulna — thin RAII wrappers over Fast DDS 2.9: one participant per node, typed writers and
// readers. The reader never blocks: take_latest() hands over the newest sample if there is
// one. Its listener counts missed deadlines and liveliness changes — what the watchdogs of
// the nodes read (a lost writer shows up as alive_writers() == 0) — and every take tells its
// WriterWatch which writer each sample came from (two at once on a command or state topic is
// an alarm: writers()).
#pragma once

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>

#include "dds/topics.hpp"
#include "dds/writer_watch.hpp"

namespace ulna::dds {

namespace fd = eprosima::fastdds::dds;

/// One DDS participant of a node, on `domain` (ULNA_DDS_DOMAIN or 0 by default).
/// Topics are created once per name and shared by the node's writers and readers.
class Participant {
 public:
  Participant(int domain, const std::string& node_name);
  /// With `listener` told of every remote endpoint discovered (on_subscriber_discovery,
  /// on_publisher_discovery: what `ulna unitree check` lists); it must outlive the participant.
  Participant(int domain, const std::string& node_name, fd::DomainParticipantListener* listener);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  template <class PubSubType>
  fd::Topic* topic(const std::string& name) {
    auto it = topics_.find(name);
    if (it != topics_.end()) return it->second;
    fd::TypeSupport type(new PubSubType());
    type.register_type(participant_);  // idempotent for the same type
    fd::Topic* t = participant_->create_topic(name, type.get_type_name(), fd::TOPIC_QOS_DEFAULT);
    if (t == nullptr) throw std::runtime_error("dds: cannot create topic " + name);
    topics_[name] = t;
    return t;
  }
  fd::Publisher* publisher() { return publisher_; }
  fd::Subscriber* subscriber() { return subscriber_; }
  const std::string& name() const { return name_; }
  /// UDP only ($ULNA_DDS_TRANSPORT unset or udp): endpoints also turn Fast DDS's data sharing off,
  /// which would otherwise hand samples over in shared memory between processes of one host.
  bool network_only() const { return network_only_; }

 private:
  std::string name_;
  bool network_only_ = false;
  fd::DomainParticipant* participant_ = nullptr;
  fd::Publisher* publisher_ = nullptr;
  fd::Subscriber* subscriber_ = nullptr;
  std::map<std::string, fd::Topic*> topics_;
};

/// The system clock in ns since the Unix epoch: what senders stamp samples with (stamp_ns)
/// and what Fast DDS stamps their reception with.
std::int64_t wall_clock_ns();

/// The domain id nodes use unless told otherwise: $ULNA_DDS_DOMAIN, else 0.
int default_domain();

/// The transports a participant uses: $ULNA_DDS_TRANSPORT = unset, "udp" or "default"
/// (UDPv4 only, data sharing off: what crosses a network namespace or a real network, and
/// what survives a peer killed on the same host), "shm" (shared memory only) or "builtin"
/// (Fast DDS's built-ins: shared memory between processes of one host, UDPv4 otherwise).
/// Throws on anything else. Why UDP by default (docs/distributed.md, "Transports"): with
/// Fast DDS 2.9's shared memory, a node killed while it held a peer's port mutex makes that
/// peer throw when it next locks it (a control node terminated so), and a node restarted in
/// the killed one's place deletes the port segment its peers still write to (a restarted
/// operator was never heard).
enum class Transport { kUdp, kShm, kBuiltin };
Transport default_transport();

/// A DDS instance handle (a writer's GUID) as the WriterWatch's key.
inline WriterWatch::Key watch_key(const eprosima::fastrtps::rtps::InstanceHandle_t& h) {
  WriterWatch::Key k{};
  for (std::size_t i = 0; i < k.size(); ++i) k[i] = h.value[i];
  return k;
}

template <class PubSubType>
class Writer {
 public:
  using Msg = typename PubSubType::type;
  Writer(Participant& p, const std::string& topic, fd::DataWriterQos qos) : p_(p) {
    if (p.network_only()) qos.data_sharing().off();
    writer_ = p.publisher()->create_datawriter(p.topic<PubSubType>(topic), qos);
    if (writer_ == nullptr) throw std::runtime_error("dds: cannot create writer on " + topic);
  }
  ~Writer() { p_.publisher()->delete_datawriter(writer_); }
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;
  bool write(Msg& m) { return writer_->write(&m); }
  /// Reliable writers: blocks until every matched reader acknowledged what was written, or
  /// `timeout_s` passed; true if acknowledged.
  bool wait_acknowledged(double timeout_s) {
    return writer_->wait_for_acknowledgments(to_duration(timeout_s)) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK;
  }
  /// This writer's GUID, as a reader's SampleInfo names it (WriterWatch::ignore).
  WriterWatch::Key key() const { return watch_key(writer_->get_instance_handle()); }
  /// Readers currently matched.
  int matched() const {
    fd::PublicationMatchedStatus s;
    writer_->get_publication_matched_status(s);
    return s.current_count;
  }

 private:
  Participant& p_;
  fd::DataWriter* writer_ = nullptr;
};

template <class PubSubType>
class Reader {
 public:
  using Msg = typename PubSubType::type;
  Reader(Participant& p, const std::string& topic, fd::DataReaderQos qos) : p_(p) {
    if (p.network_only()) qos.data_sharing().off();
    reader_ = p.subscriber()->create_datareader(p.topic<PubSubType>(topic), qos, &listener_, fd::StatusMask::all());
    if (reader_ == nullptr) throw std::runtime_error("dds: cannot create reader on " + topic);
  }
  ~Reader() { p_.subscriber()->delete_datareader(reader_); }
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  /// Takes every sample waiting and leaves the newest valid one in `out`; false if none.
  bool take_latest(Msg& out) {
    return take_each([&](const Msg& m) { out = m; }) > 0;
  }
  /// Takes every sample waiting and calls fn(sample) on each valid one, oldest first (for
  /// streams with several instances in one topic, e.g. both arms' trackers, and the
  /// recorder); returns how many.
  template <class Fn>
  int take_each(Fn&& fn) {
    return take_each_timed([&](const Msg& m, std::int64_t) { fn(m); });
  }
  /// As take_each, with the time Fast DDS received each sample (system clock, ns since the
  /// Unix epoch): fn(sample, reception_ns). Senders stamp with wall_clock_ns(), so on one
  /// machine (or PTP-synchronised hosts) the difference is the transport latency.
  template <class Fn>
  int take_each_timed(Fn&& fn) {
    int n = 0;
    fd::SampleInfo info;
    while (reader_->take_next_sample(&scratch_, &info) == ReturnCode_OK()) {
      if (!info.valid_data) continue;
      received_.fetch_add(1, std::memory_order_relaxed);
      const auto received_ns = static_cast<std::int64_t>(info.reception_timestamp.to_ns());
      watch_.observe(watch_key(info.publication_handle), 1e-9 * static_cast<double>(received_ns));
      fn(static_cast<const Msg&>(scratch_), received_ns);
      ++n;
    }
    return n;
  }
  /// Blocks until a sample is waiting or `timeout_s` passed (nodes' receive threads, not
  /// the control cycle). True if a sample is waiting.
  bool wait(double timeout_s) { return reader_->wait_for_unread_message(to_duration(timeout_s)); }
  std::uint64_t received() const { return received_.load(std::memory_order_relaxed); }
  std::uint64_t deadlines_missed() const { return listener_.deadline_missed.load(std::memory_order_relaxed); }
  int alive_writers() const { return listener_.alive.load(std::memory_order_relaxed); }
  int matched_writers() const { return listener_.matched.load(std::memory_order_relaxed); }
  /// The writers of the samples taken (by the thread that takes them).
  WriterWatch& writers() { return watch_; }
  const WriterWatch& writers() const { return watch_; }

 private:
  static eprosima::fastrtps::types::ReturnCode_t ReturnCode_OK() { return eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK; }
  struct Listener : fd::DataReaderListener {
    std::atomic<std::uint64_t> deadline_missed{0};
    std::atomic<int> alive{0};
    std::atomic<int> matched{0};
    void on_requested_deadline_missed(fd::DataReader*, const fd::RequestedDeadlineMissedStatus& s) override {
      deadline_missed.store(static_cast<std::uint64_t>(s.total_count), std::memory_order_relaxed);
    }
    void on_liveliness_changed(fd::DataReader*, const fd::LivelinessChangedStatus& s) override {
      alive.store(s.alive_count, std::memory_order_relaxed);
    }
    void on_subscription_matched(fd::DataReader*, const fd::SubscriptionMatchedStatus& s) override {
      matched.store(s.current_count, std::memory_order_relaxed);
    }
  };
  Participant& p_;
  Listener listener_;
  fd::DataReader* reader_ = nullptr;
  Msg scratch_;
  WriterWatch watch_;
  std::atomic<std::uint64_t> received_{0};
};

}  // namespace ulna::dds

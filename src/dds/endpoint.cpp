#include "dds/endpoint.hpp"

#include <chrono>
#include <cstdlib>
#include <memory>

#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>

namespace ulna::dds {

std::int64_t wall_clock_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}

int default_domain() {
  if (const char* d = std::getenv("ULNA_DDS_DOMAIN")) {
    char* end = nullptr;
    const long v = std::strtol(d, &end, 10);
    if (end != d && *end == '\0' && v >= 0 && v <= 232) return static_cast<int>(v);
    throw std::runtime_error(std::string("ULNA_DDS_DOMAIN must be an integer in [0, 232], got '") + d + "'");
  }
  return 0;
}

Transport default_transport() {
  const char* t = std::getenv("ULNA_DDS_TRANSPORT");
  if (t == nullptr || std::string(t).empty() || std::string(t) == "default" || std::string(t) == "udp") return Transport::kUdp;
  if (std::string(t) == "shm") return Transport::kShm;
  if (std::string(t) == "builtin") return Transport::kBuiltin;
  throw std::runtime_error(std::string("ULNA_DDS_TRANSPORT must be udp (the default), shm or builtin, got '") + t + "'");
}

Participant::Participant(int domain, const std::string& node_name) : Participant(domain, node_name, nullptr) {}

Participant::Participant(int domain, const std::string& node_name, fd::DomainParticipantListener* listener) : name_(node_name) {
  fd::DomainParticipantQos qos = fd::PARTICIPANT_QOS_DEFAULT;
  qos.name("ulna_" + node_name);
  switch (default_transport()) {
    case Transport::kBuiltin:
      break;
    case Transport::kUdp: {
      network_only_ = true;
      qos.transport().use_builtin_transports = false;
      auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
      // $ULNA_DDS_INTERFACE: the one address to use (a namespace's veth), so that no peer is
      // told about loopback addresses it cannot reach
      if (const char* ip = std::getenv("ULNA_DDS_INTERFACE"); ip != nullptr && *ip != '\0') {
        udp->interfaceWhiteList.emplace_back(ip);
      }
      qos.transport().user_transports.push_back(udp);
      break;
    }
    case Transport::kShm:
      qos.transport().use_builtin_transports = false;
      qos.transport().user_transports.push_back(std::make_shared<eprosima::fastdds::rtps::SharedMemTransportDescriptor>());
      break;
  }
  participant_ = fd::DomainParticipantFactory::get_instance()->create_participant(domain, qos, listener);
  if (participant_ == nullptr) throw std::runtime_error("dds: cannot create participant on domain " + std::to_string(domain));
  publisher_ = participant_->create_publisher(fd::PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(fd::SUBSCRIBER_QOS_DEFAULT);
  if (publisher_ == nullptr || subscriber_ == nullptr) throw std::runtime_error("dds: cannot create publisher/subscriber");
}

Participant::~Participant() {
  if (participant_ == nullptr) return;
  participant_->delete_contained_entities();
  fd::DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

}  // namespace ulna::dds

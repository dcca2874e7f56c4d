#pragma once
/// DomainParticipant creation with the transport configured in code (never by an XML profile,
/// which silently falls back to 0.0.0.0 and multicast when it fails to load).
///
/// Profiles:
///  - shm (default): shared memory only; no socket is opened for user or discovery traffic.
///  - udp: UDPv4 whitelisted to 127.0.0.1, unicast discovery to 127.0.0.1 only (no multicast),
///    initial peers covering `max_participants` participant ids on this host.
///  - lan: UDPv4 on one named interface with multicast discovery, for real multi-host runs.
///    Never used by tests or demos.

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <cstdint>
#include <map>
#include <string>

namespace formation::dds {

enum class Transport { kShm, kUdp, kLan };
Transport parse_transport(const std::string& name);  // shm | udp | lan
const char* transport_name(Transport transport);

struct ParticipantOptions {
  int domain_id = 0;
  Transport transport = Transport::kShm;
  std::string name = "formation";
  /// Every participant of the run (udp: the initial-peer range; default 4 is too small).
  int max_participants = 64;
  /// lan only: the interface address to use (e.g. 192.168.1.10).
  std::string lan_interface;
  /// Discovery through a Fast DDS discovery server at "ip:port" (udp/lan) instead of simple
  /// (announce-to-all) discovery; empty: simple discovery.
  std::string discovery_server;
  /// This participant is that server (udp: listening on 127.0.0.1:discovery_port).
  bool is_discovery_server = false;
  int discovery_port = 0;
};

/// GUID prefix of the run's discovery server (Fast DDS's default for server id 0).
inline constexpr const char* kDiscoveryServerPrefix = "44.53.00.5f.45.50.52.4f.53.49.4d.41";

/// Domain ids are 0-232 (Fast DDS port mapping); a random one unless the user gives one.
int random_domain_id();

/// Owns one DomainParticipant with one Publisher and one Subscriber; registers types and
/// topics once. Torn down with delete_contained_entities() in the destructor.
class Participant {
 public:
  explicit Participant(const ParticipantOptions& options);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  eprosima::fastdds::dds::DomainParticipant* get() { return participant_; }
  eprosima::fastdds::dds::Publisher* publisher() { return publisher_; }
  eprosima::fastdds::dds::Subscriber* subscriber() { return subscriber_; }
  const ParticipantOptions& options() const { return options_; }

  /// The topic of that name, created on first use with type T's PubSubType.
  template <class PubSubType>
  eprosima::fastdds::dds::Topic* topic(const std::string& name) {
    auto it = topics_.find(name);
    if (it != topics_.end()) return it->second;
    eprosima::fastdds::dds::TypeSupport type(new PubSubType());
    return make_topic(name, type);
  }

 private:
  eprosima::fastdds::dds::Topic* make_topic(const std::string& name,
                                            eprosima::fastdds::dds::TypeSupport type);

  ParticipantOptions options_;
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  std::map<std::string, eprosima::fastdds::dds::Topic*> topics_;
};

/// The participant QoS for a profile (exposed for the loopback-only tests).
eprosima::fastdds::dds::DomainParticipantQos participant_qos(const ParticipantOptions& options);

}  // namespace formation::dds

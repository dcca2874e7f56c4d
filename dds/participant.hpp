#pragma once
/// DomainParticipant creation with the transport configured in code (never by an XML profile,
/// which silently falls back to 0.0.0.0 and multicast when it fails to load).
///
/// Profiles:
///  - shm (default): shared memory only; no socket is opened for user or discovery traffic.
///  - udp: UDPv4 whitelisted to 127.0.0.1, unicast discovery to 127.0.0.1 only (no multicast).
///    A run on several hosts (scenario hosts) gives each participant its host's address
///    instead, and the address of every peer id: still unicast to exactly those, no multicast.
///  Both: with a participant id, discovery is unicast to the run's block of ids (or through the
///  run's discovery server); without one, to participant ids 0 ... max_participants.
///  - lan: UDPv4 on one named interface with multicast discovery, for real multi-host runs.
///    Never used by tests or demos.

#include <cstdint>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include "dds/ids.hpp"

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
  /// udp only: this participant's address (the only interface it uses); empty: 127.0.0.1.
  std::string address;
  /// udp only: the address of each participant id it discovers (absent ids: `address`). With
  /// participant_id -1 and this set, discovery goes to exactly these ids (a guest that knows
  /// only the launcher of a run on several hosts).
  std::map<int, std::string> id_addresses;
  /// lan only: the interface address to use (e.g. 192.168.1.10).
  std::string lan_interface;
  /// lan only: discovery through a Fast DDS discovery server at "ip:port" instead of simple
  /// (multicast) discovery; empty: simple discovery.
  std::string discovery_server;
  /// shm and udp: this participant's id in the run's block (dds/ids.hpp; its ports follow from
  /// it) and the block's ids [peer_first, peer_first + peer_count). With an id, discovery is
  /// unicast to exactly the block's participants (or through its server) and no multicast
  /// locator exists. -1: Fast DDS picks the id, and discovery covers ids 0 ... max_participants.
  int participant_id = -1;
  int peer_first = 0;
  int peer_count = 0;
  /// Simple discovery with an id: the ids (in the block) this participant announces itself to;
  /// empty: every other id of the block. A run gives each process the ids it shares a topic
  /// with, so discovery grows with the graph's edges instead of N^2. An announcement makes the
  /// receiver announce itself back, so each pair needs to be listed on one side only.
  std::vector<int> discovery_peers;
  /// The participant id of the run's discovery server (in the block); -1: simple discovery
  /// (to discovery_peers, or to every other id of the block).
  int server_id = -1;
  /// What the server's GUID prefix is made from (discovery_server_prefix); empty: run_id. A run
  /// on several hosts uses its domain ("domain-42"), which a joiner knows before the run id.
  std::string server_key;
  /// The run's identity. Every publisher and subscriber is in the partition run_partition(run_id)
  /// and the participant announces run_user_data(run_id), so two runs on one domain never match
  /// each other's endpoints (their participants still see each other: foreign_runs()).
  std::string run_id;
  /// DDS Security (dds/security.hpp): the directory `formation certs` made; the participant
  /// authenticates as identity `name`, encrypts and is held to its permissions. Empty: off.
  std::string security_dir;
  /// ROS 2 conventions (scenario dds.naming: ros2): topic "rt/" + name, types registered as
  /// ROS 2 names them ("formation::msg::dds_::PlantState_") and unkeyed (ROS 2 messages have
  /// no key, and Fast DDS matches a keyed writer only with a keyed reader), endpoints in the
  /// default partition (ROS 2 uses none). Runs are then isolated by domain only.
  bool ros2_naming = false;
};

/// "rt/<name>": the DDS topic ROS 2 gives the ROS topic /<name>.
std::string ros2_topic_name(const std::string& name);
/// ROS 2's DDS type name of an IDL type "pkg::msg::Name": "pkg::msg::dds_::Name_".
std::string ros2_type_name(const std::string& idl_type_name);

/// "formation-<run_id>" ("formation" for an empty id): the partition of a run's endpoints.
std::string run_partition(const std::string& run_id);
/// "formation-run=<run_id>": the participant user data announcing a run.
std::string run_user_data(const std::string& run_id);

/// GUID prefix of a run's discovery server: 44.53, six bytes of the run id, "_FOR".
std::string discovery_server_prefix(const std::string& run_id);

/// Domain ids are 0-232 (Fast DDS port mapping); a random one unless the user gives one, low
/// enough that `participants` ids from 0 keep their ports below 65536.
int random_domain_id(int participants = 1);

/// Options for a guest of a live run (formation fault, a test's rogue writer): its own id
/// (outside the run's block), discovery to the block's ids or through the run's server.
ParticipantOptions guest_options(const IdBlock& run, int own_id, Transport transport,
                                 const std::string& name);

/// Owns one DomainParticipant with one Publisher and one Subscriber (both in the run's
/// partition); registers types and topics once. Torn down with delete_contained_entities() in
/// the destructor.
///
/// The participant lease is infinite (see participant_qos): Fast DDS 2.9.1 asserts in
/// PDP.cpp:1140 when a remote participant's lease timer fires while that participant's
/// "leaving" announcement is being processed, which happens at teardown with many
/// participants. A crashed peer is then never dropped from discovery; the launcher supervises
/// processes by PID, and writer liveliness (realtime) detects dead writers.
class Participant {
 public:
  explicit Participant(const ParticipantOptions& options);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  eprosima::fastdds::dds::DomainParticipant* get() { return participant_; }
  eprosima::fastdds::dds::Publisher* publisher() { return publisher_; }
  eprosima::fastdds::dds::Subscriber* subscriber() { return subscriber_; }
  /// A publisher and subscriber in the run-less partition run_partition(""), created on first
  /// use: where `formation join` meets a launcher whose run id it does not know yet.
  eprosima::fastdds::dds::Publisher* join_publisher();
  eprosima::fastdds::dds::Subscriber* join_subscriber();
  const ParticipantOptions& options() const { return options_; }

  /// Run ids announced by the other participants seen on the domain that are not ours (another
  /// `formation run` on the same domain id; isolated from this one by partition).
  std::set<std::string> foreign_runs() const;
  /// Other participants of our own run discovered so far (a restarted process counts again).
  int discovered_of_own_run() const;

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

  class DiscoveryListener;
  ParticipantOptions options_;
  std::unique_ptr<DiscoveryListener> listener_;
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Publisher* join_publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* join_subscriber_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  std::map<std::string, eprosima::fastdds::dds::Topic*> topics_;
};

/// The participant QoS for a profile (exposed for the loopback-only tests).
eprosima::fastdds::dds::DomainParticipantQos participant_qos(const ParticipantOptions& options);

}  // namespace formation::dds

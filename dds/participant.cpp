#include "dds/participant.hpp"

#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPFinder.h>
#include <fastrtps/utils/IPLocator.h>
#include <fastrtps/utils/md5.h>

#include <algorithm>
#include <cstdio>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/publisher/qos/PublisherQos.hpp>
#include <fastdds/dds/subscriber/qos/SubscriberQos.hpp>
#include <functional>
#include <mutex>
#include <random>
#include <sstream>
#include <stdexcept>

#include "dds/ids.hpp"
#include "dds/security.hpp"
#include "formationTypeObject.h"

namespace formation::dds {

namespace fdds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;

Transport parse_transport(const std::string& name) {
  if (name == "shm") return Transport::kShm;
  if (name == "udp") return Transport::kUdp;
  if (name == "lan") return Transport::kLan;
  throw std::invalid_argument("unknown transport '" + name + "' (shm | udp | lan)");
}

const char* transport_name(Transport t) {
  switch (t) {
    case Transport::kShm:
      return "shm";
    case Transport::kUdp:
      return "udp";
    case Transport::kLan:
      return "lan";
  }
  return "?";
}

std::string ros2_topic_name(const std::string& name) { return "rt/" + name; }

std::string ros2_type_name(const std::string& idl_type_name) {
  const auto last = idl_type_name.rfind("::");
  if (last == std::string::npos) return idl_type_name + "_";
  return idl_type_name.substr(0, last) + "::dds_::" + idl_type_name.substr(last + 2) + "_";
}

std::string run_partition(const std::string& run_id) {
  return run_id.empty() ? "formation" : "formation-" + run_id;
}

std::string run_user_data(const std::string& run_id) { return "formation-run=" + run_id; }

int random_domain_id(int participants) {
  int domains = 233;
  while (domains > 1 && user_port(domains - 1, participants - 1) > 65535) --domains;
  std::random_device rd;
  return static_cast<int>(rd() % static_cast<unsigned>(domains));
}

ParticipantOptions guest_options(const IdBlock& run, int own_id, Transport transport,
                                 const std::string& name) {
  ParticipantOptions o;
  o.domain_id = run.domain;
  o.transport = transport;
  o.name = name;
  o.run_id = run.run_id;
  o.participant_id = own_id;
  o.peer_first = run.first;
  o.peer_count = run.count;
  o.server_id = run.server;
  return o;
}

std::string discovery_server_prefix(const std::string& run_id) {
  // Six bytes of the run id (12 hex digits; anything else is hashed), so two runs' servers on
  // one domain never share a GUID.
  std::string hex = run_id;
  if (hex.size() != 12 || hex.find_first_not_of("0123456789abcdef") != std::string::npos) {
    char text[17];
    std::snprintf(
        text, sizeof text, "%012llx",
        static_cast<unsigned long long>(std::hash<std::string>{}(run_id)&0xffffffffffffULL));
    hex = text;
  }
  std::string out = "44.53";
  for (std::size_t i = 0; i < 12; i += 2) out += "." + hex.substr(i, 2);
  return out + ".5f.46.4f.52";
}

namespace {

rtps::Locator_t udp_locator(const std::string& address, uint32_t port) {
  rtps::Locator_t l;
  l.kind = LOCATOR_KIND_UDPv4;
  rtps::IPLocator::setIPv4(l, address);
  l.port = port;
  return l;
}

/// This host's id as Fast DDS computes it (src/cpp/utils/Host.hpp, not installed): shared-memory
/// locators carry it, and a peer ignores locators of another host.
std::uint16_t host_id() {
  static const std::uint16_t id = [] {
    rtps::LocatorList_t locators;
    rtps::IPFinder::getIP4Address(&locators);
    std::uint16_t v = 0;
    if (locators.empty()) {
      reinterpret_cast<std::uint8_t*>(&v)[0] = 127;
      reinterpret_cast<std::uint8_t*>(&v)[1] = 1;
      return v;
    }
    MD5 md5;  // fastrtps/utils/md5.h: global namespace
    for (const auto& l : locators) md5.update(l.address, sizeof(l.address));
    md5.finalize();
    for (std::size_t i = 0; i < sizeof(md5.digest); i += 2) {
      v ^= static_cast<std::uint16_t>((md5.digest[i] << 8) | md5.digest[i + 1]);
    }
    return v;
  }();
  return id;
}

/// The address of participant `id` (udp): its host's, or this participant's own.
std::string address_of(const ParticipantOptions& o, int id) {
  auto it = o.id_addresses.find(id);
  if (it != o.id_addresses.end()) return it->second;
  return o.address.empty() ? "127.0.0.1" : o.address;
}

/// A unicast locator of participant `id` for the profile's transport: shm on this host, or udp
/// on its address (127.0.0.1 on one host).
rtps::Locator_t peer_locator(const ParticipantOptions& o, int id, long port) {
  if (o.transport == Transport::kUdp)
    return udp_locator(address_of(o, id), static_cast<uint32_t>(port));
  rtps::Locator_t l;
  l.kind = LOCATOR_KIND_SHM;
  l.port = static_cast<uint32_t>(port);
  l.address[0] = 'U';
  l.address[1] = static_cast<rtps::octet>(host_id());
  l.address[2] = static_cast<rtps::octet>(host_id() >> 8);
  return l;
}

std::string server_key(const ParticipantOptions& o) {
  return o.server_key.empty() ? o.run_id : o.server_key;
}

/// A client of the run's discovery server, participant server_id (at its address).
void add_run_server(fdds::DomainParticipantQos& qos, const ParticipantOptions& o) {
  rtps::RemoteServerAttributes remote;
  remote.ReadguidPrefix(discovery_server_prefix(server_key(o)).c_str());
  remote.metatrafficUnicastLocatorList.push_back(
      peer_locator(o, o.server_id, metatraffic_port(o.domain_id, o.server_id)));
  auto& builtin = qos.wire_protocol().builtin;
  builtin.discovery_config.discoveryProtocol = rtps::DiscoveryProtocol_t::CLIENT;
  builtin.discovery_config.m_DiscoveryServers.push_back(remote);
}

/// shm and udp: unicast locators only; discovery to the run's block, or through its server.
void configure_local(fdds::DomainParticipantQos& qos, const ParticipantOptions& o) {
  auto& wire = qos.wire_protocol();
  auto& builtin = wire.builtin;
  builtin.metatrafficMulticastLocatorList.clear();
  builtin.metatrafficUnicastLocatorList.clear();
  builtin.initialPeersList.clear();
  wire.default_unicast_locator_list.clear();
  wire.default_multicast_locator_list.clear();
  const int self = o.participant_id;  // peer_locator(o, self, ...): this participant's address
  if (o.participant_id < 0) {
    // Port 0: filled in from the domain and the participant id Fast DDS picks; the initial
    // peers then cover ids 0 ... max_participants - 1 (maxInitialPeersRange), or exactly the
    // ids of id_addresses.
    builtin.metatrafficUnicastLocatorList.push_back(peer_locator(o, self, 0));
    wire.default_unicast_locator_list.push_back(peer_locator(o, self, 0));
    if (o.server_id >= 0) {
      add_run_server(qos, o);  // a guest of a run with a server
    } else if (o.id_addresses.empty()) {
      builtin.initialPeersList.push_back(peer_locator(o, self, 0));
    } else {
      for (const auto& [id, address] : o.id_addresses)
        builtin.initialPeersList.push_back(peer_locator(o, id, metatraffic_port(o.domain_id, id)));
    }
    return;
  }
  // (A guest's own id lies outside the block; the server is always inside it.)
  if (o.peer_count <= 0 || (o.server_id >= 0 && (o.server_id < o.peer_first ||
                                                 o.server_id >= o.peer_first + o.peer_count))) {
    throw std::invalid_argument("the run's ids " + std::to_string(o.peer_first) + "+" +
                                std::to_string(o.peer_count) + " do not hold its server " +
                                std::to_string(o.server_id));
  }
  wire.participant_id = o.participant_id;
  builtin.metatrafficUnicastLocatorList.push_back(
      peer_locator(o, self, metatraffic_port(o.domain_id, o.participant_id)));
  wire.default_unicast_locator_list.push_back(
      peer_locator(o, self, user_port(o.domain_id, o.participant_id)));
  if (o.server_id == o.participant_id) {
    builtin.discovery_config.discoveryProtocol = rtps::DiscoveryProtocol_t::SERVER;
    std::istringstream(discovery_server_prefix(server_key(o))) >> wire.prefix;
  } else if (o.server_id >= 0) {
    add_run_server(qos, o);
  } else {
    std::vector<int> peers = o.discovery_peers;
    if (peers.empty()) {
      for (int id = o.peer_first; id < o.peer_first + o.peer_count; ++id) peers.push_back(id);
    }
    for (int id : peers) {
      if (id == o.participant_id) continue;
      if (id < o.peer_first || id >= o.peer_first + o.peer_count) {
        throw std::invalid_argument("discovery peer " + std::to_string(id) +
                                    " is outside the run's ids " + std::to_string(o.peer_first) +
                                    "+" + std::to_string(o.peer_count));
      }
      builtin.initialPeersList.push_back(peer_locator(o, id, metatraffic_port(o.domain_id, id)));
    }
  }
}

void add_discovery_server(fdds::DomainParticipantQos& qos, const std::string& server) {
  const auto colon = server.rfind(':');
  if (colon == std::string::npos) {
    throw std::invalid_argument("discovery server must be ip:port, got '" + server + "'");
  }
  rtps::RemoteServerAttributes remote;
  remote.ReadguidPrefix("44.53.00.5f.45.50.52.4f.53.49.4d.41");  // Fast DDS's server id 0
  remote.metatrafficUnicastLocatorList.push_back(udp_locator(
      server.substr(0, colon), static_cast<uint32_t>(std::stoul(server.substr(colon + 1)))));
  qos.wire_protocol().builtin.discovery_config.discoveryProtocol =
      rtps::DiscoveryProtocol_t::CLIENT;
  qos.wire_protocol().builtin.discovery_config.m_DiscoveryServers.push_back(remote);
}

}  // namespace

fdds::DomainParticipantQos participant_qos(const ParticipantOptions& o) {
  fdds::DomainParticipantQos qos = fdds::PARTICIPANT_QOS_DEFAULT;
  qos.name(o.name);
  qos.transport().use_builtin_transports = false;
  auto& builtin = qos.wire_protocol().builtin;
  // Infinite lease: a remote participant's lease timer never fires, so the PDP.cpp:1140
  // teardown race of Fast DDS 2.9.1 (timer callback vs. the peer's DATA(p[UD])) cannot happen.
  // It is the remote's announced lease that arms the timer: every participant sets this.
  builtin.discovery_config.leaseDuration = eprosima::fastrtps::c_TimeInfinite;
  builtin.discovery_config.leaseDuration_announcementperiod = eprosima::fastrtps::Duration_t(1, 0);
  const std::string user_data = run_user_data(o.run_id);
  qos.user_data().data_vec(
      std::vector<eprosima::fastrtps::rtps::octet>(user_data.begin(), user_data.end()));

  if (!o.security_dir.empty()) add_security_properties(qos, o.security_dir, o.name);

  switch (o.transport) {
    case Transport::kShm: {
      auto shm = std::make_shared<eprosima::fastdds::rtps::SharedMemTransportDescriptor>();
      // Room for the bursts of lockstep (the leader's window, the monitor's many readers): a
      // full segment or port queue drops datagrams that reliability must then repair.
      // (A larger segment for the discovery server, 13 MiB at N = 50, matched no sooner.)
      shm->segment_size(1024 * 1024);
      shm->port_queue_capacity(4096);
      shm->maxInitialPeersRange = static_cast<uint32_t>(o.max_participants);
      qos.transport().user_transports.push_back(shm);
      configure_local(qos, o);
      break;
    }
    case Transport::kUdp: {
      auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
      udp->interfaceWhiteList = {o.address.empty() ? "127.0.0.1" : o.address};
      udp->maxInitialPeersRange = static_cast<uint32_t>(o.max_participants);
      qos.transport().user_transports.push_back(udp);
      configure_local(qos, o);
      break;
    }
    case Transport::kLan: {
      if (o.lan_interface.empty()) {
        throw std::invalid_argument("the lan transport needs --interface ADDRESS");
      }
      auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
      udp->interfaceWhiteList = {o.lan_interface};
      udp->maxInitialPeersRange = static_cast<uint32_t>(o.max_participants);
      qos.transport().user_transports.push_back(udp);
      if (!o.discovery_server.empty()) add_discovery_server(qos, o.discovery_server);
      break;
    }
  }
  return qos;
}

/// Records the run ids other participants announce in their user data, and counts the
/// participants of our own run.
class Participant::DiscoveryListener : public fdds::DomainParticipantListener {
 public:
  explicit DiscoveryListener(std::string own) : own_(std::move(own)) {}
  void on_participant_discovery(fdds::DomainParticipant*,
                                rtps::ParticipantDiscoveryInfo&& info) override {
    if (info.status != rtps::ParticipantDiscoveryInfo::DISCOVERED_PARTICIPANT) return;
    const auto& data = info.info.m_userData.data_vec();
    const std::string text(data.begin(), data.end());
    const std::string prefix = run_user_data("");
    if (text.rfind(prefix, 0) != 0) return;
    std::lock_guard<std::mutex> lock(mutex_);
    if (text == own_) {
      own_run_.insert(info.info.m_guid);
    } else if (text.size() > prefix.size()) {  // (`formation join` announces no run)
      foreign_.insert(text.substr(prefix.size()));
    }
  }
  int own_run() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return static_cast<int>(own_run_.size());
  }
  std::set<std::string> foreign() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return foreign_;
  }

 private:
  std::string own_;
  mutable std::mutex mutex_;
  std::set<std::string> foreign_;
  std::set<rtps::GUID_t> own_run_;
};

Participant::Participant(const ParticipantOptions& options)
    : options_(options),
      listener_(std::make_unique<DiscoveryListener>(run_user_data(options.run_id))) {
  if (options.domain_id < 0 || options.domain_id > 232) {
    throw std::invalid_argument("domain id must be in 0-232, got " +
                                std::to_string(options.domain_id));
  }
  // The types' TypeObjects, for the discovery data (fastddsgen -typeobject; idl/CMakeLists.txt).
  static std::once_flag types_once;
  std::call_once(types_once, [] { registerformationTypes(); });
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  participant_ = factory->create_participant(options.domain_id, participant_qos(options),
                                             listener_.get(), fdds::StatusMask::none());
  if (participant_ == nullptr) throw std::runtime_error("cannot create the DDS participant");
  fdds::PublisherQos pub_qos = fdds::PUBLISHER_QOS_DEFAULT;
  fdds::SubscriberQos sub_qos = fdds::SUBSCRIBER_QOS_DEFAULT;
  if (!options.ros2_naming) {  // ROS 2 readers are in the default partition
    pub_qos.partition().push_back(run_partition(options.run_id).c_str());
    sub_qos.partition().push_back(run_partition(options.run_id).c_str());
  }
  publisher_ = participant_->create_publisher(pub_qos);
  subscriber_ = participant_->create_subscriber(sub_qos);
  if (publisher_ == nullptr || subscriber_ == nullptr) {
    factory->delete_participant(participant_);
    throw std::runtime_error("cannot create the DDS publisher/subscriber");
  }
}

Participant::~Participant() {
  if (participant_ == nullptr) return;
  participant_->delete_contained_entities();
  fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

fdds::Publisher* Participant::join_publisher() {
  if (join_publisher_ == nullptr) {
    fdds::PublisherQos qos = fdds::PUBLISHER_QOS_DEFAULT;
    qos.partition().push_back(run_partition("").c_str());
    join_publisher_ = participant_->create_publisher(qos);
    if (join_publisher_ == nullptr) throw std::runtime_error("cannot create the join publisher");
  }
  return join_publisher_;
}

fdds::Subscriber* Participant::join_subscriber() {
  if (join_subscriber_ == nullptr) {
    fdds::SubscriberQos qos = fdds::SUBSCRIBER_QOS_DEFAULT;
    qos.partition().push_back(run_partition("").c_str());
    join_subscriber_ = participant_->create_subscriber(qos);
    if (join_subscriber_ == nullptr) throw std::runtime_error("cannot create the join subscriber");
  }
  return join_subscriber_;
}

std::set<std::string> Participant::foreign_runs() const { return listener_->foreign(); }

int Participant::discovered_of_own_run() const { return listener_->own_run(); }

fdds::Topic* Participant::make_topic(const std::string& name, fdds::TypeSupport type) {
  std::string type_name = type.get_type_name();
  std::string topic_name = name;
  if (options_.ros2_naming) {
    type_name = ros2_type_name(type_name);
    topic_name = ros2_topic_name(name);
    type->m_isGetKeyDefined = false;  // unkeyed, as ROS 2's messages
  }
  if (participant_->find_type(type_name).empty() &&
      type.register_type(participant_, type_name) != ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error("cannot register DDS type " + type_name);
  }
  fdds::Topic* t = participant_->create_topic(topic_name, type_name, fdds::TOPIC_QOS_DEFAULT);
  if (t == nullptr) throw std::runtime_error("cannot create DDS topic " + name);
  topics_[name] = t;
  return t;
}

}  // namespace formation::dds

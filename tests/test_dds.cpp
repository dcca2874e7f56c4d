// The transport profiles are loopback-only: proved on the sockets this process really opens.

#include <dirent.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "dds/endpoint.hpp"
#include "dds/participant.hpp"
#include "formationPubSubTypes.h"

namespace formation::dds {
namespace {

/// Socket inodes held by this process.
std::set<std::string> my_socket_inodes() {
  std::set<std::string> inodes;
  DIR* d = opendir("/proc/self/fd");
  if (d == nullptr) return inodes;
  while (dirent* e = readdir(d)) {
    char target[256] = {};
    const std::string path = std::string("/proc/self/fd/") + e->d_name;
    const ssize_t len = readlink(path.c_str(), target, sizeof target - 1);
    if (len <= 0) continue;
    const std::string t(target, static_cast<std::size_t>(len));
    if (t.rfind("socket:[", 0) == 0) inodes.insert(t.substr(8, t.size() - 9));
  }
  closedir(d);
  return inodes;
}

struct BoundSocket {
  std::string table;
  std::string local;  // hex address:port as in /proc/net/*
};

/// This process's sockets in /proc/self/net/{udp,udp6,tcp,tcp6}.
std::vector<BoundSocket> my_sockets() {
  const std::set<std::string> inodes = my_socket_inodes();
  std::vector<BoundSocket> out;
  for (const char* table : {"udp", "udp6", "tcp", "tcp6"}) {
    std::ifstream in(std::string("/proc/self/net/") + table);
    std::string line;
    std::getline(in, line);  // header
    while (std::getline(in, line)) {
      std::istringstream ls(line);
      std::string sl, local, remote, st, queues, tr, retr, uid, timeout, inode;
      ls >> sl >> local >> remote >> st >> queues >> tr >> retr >> uid >> timeout >> inode;
      if (inodes.count(inode)) out.push_back({table, local});
    }
  }
  return out;
}

/// Multicast groups joined on any interface (hex, as in /proc/net/igmp).
std::set<std::string> igmp_groups() {
  std::set<std::string> groups;
  std::ifstream in("/proc/net/igmp");
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string first;
    ls >> first;
    if (first.size() == 8 && line.find('\t') == 0) groups.insert(first);
  }
  return groups;
}

/// Writer and reader in two participants of one profile; true if a sample got through.
bool exchange(Transport transport, int domain, std::vector<BoundSocket>& sockets) {
  ParticipantOptions o;
  o.domain_id = domain;
  o.transport = transport;
  o.max_participants = 4;
  o.name = "proof-writer";
  Participant pw(o);
  o.name = "proof-reader";
  Participant pr(o);
  std::atomic<int> got{0};
  Writer<msg::LeaderStatePubSubType> w(pw, "formation/leader", lockstep_qos());
  Reader<msg::LeaderStatePubSubType> r(pr, "formation/leader", lockstep_qos(),
                                       [&](const msg::LeaderState& m, const auto&) {
                                         if (m.step() == 42) ++got;
                                       });
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while ((w.matched() < 1 || r.matched() < 1) && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  msg::LeaderState m;
  m.step(42);
  w.write(m);
  while (got.load() == 0 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  sockets = my_sockets();
  return got.load() == 1;
}

TEST(LoopbackOnly, SharedMemoryProfileOpensNoSocket) {
  const auto groups_before = igmp_groups();
  ASSERT_FALSE(groups_before.empty()) << "cannot read /proc/net/igmp (all-hosts group missing)";
  std::vector<BoundSocket> sockets;
  ASSERT_TRUE(exchange(Transport::kShm, 201, sockets)) << "the sample did not arrive over shm";
  EXPECT_TRUE(sockets.empty()) << "shm profile opened " << sockets.size() << " sockets, e.g. "
                               << (sockets.empty() ? ""
                                                   : sockets[0].table + " " + sockets[0].local);
  EXPECT_EQ(igmp_groups(), groups_before) << "a multicast group was joined";
}

TEST(LoopbackOnly, UdpProfileBindsOnlyTo127001AndJoinsNoMulticastGroup) {
  const auto groups_before = igmp_groups();
  ASSERT_FALSE(groups_before.empty()) << "cannot read /proc/net/igmp (all-hosts group missing)";
  std::vector<BoundSocket> sockets;
  ASSERT_TRUE(exchange(Transport::kUdp, 202, sockets)) << "the sample did not arrive over udp";
  ASSERT_FALSE(sockets.empty()) << "the udp profile should have opened sockets";
  for (const auto& s : sockets) {
    EXPECT_EQ(s.table, "udp") << "unexpected " << s.table << " socket " << s.local;
    // 0100007F is 127.0.0.1 in /proc/net/udp's little-endian hex; 00000000 would be 0.0.0.0.
    EXPECT_EQ(s.local.substr(0, 8), "0100007F") << "socket bound to " << s.local;
  }
  EXPECT_EQ(igmp_groups(), groups_before) << "a multicast group was joined";
}

TEST(LoopbackOnly, UdpQosHasNoMulticastLocator) {
  ParticipantOptions o;
  o.transport = Transport::kUdp;
  o.max_participants = 42;
  const auto qos = participant_qos(o);
  EXPECT_FALSE(qos.transport().use_builtin_transports);
  EXPECT_TRUE(qos.wire_protocol().builtin.metatrafficMulticastLocatorList.empty());
  EXPECT_TRUE(qos.wire_protocol().default_multicast_locator_list.empty());
  ASSERT_EQ(qos.transport().user_transports.size(), 1u);
  EXPECT_EQ(qos.transport().user_transports[0]->max_initial_peers_range(), 42u);
}

TEST(ParticipantIds, TwoClaimsOnOneDomainGetDisjointBlocksAndSeeEachOther) {
  const int domain = 203;
  auto a = std::make_unique<IdClaim>(domain, 5, "aaaaaaaaaaaa", 0, false);
  IdClaim b(domain, 3, "bbbbbbbbbbbb", -1, false);
  EXPECT_EQ(a->block().first, 0);
  EXPECT_EQ(a->block().server, 0);
  EXPECT_EQ(b.block().first, 5);
  EXPECT_EQ(b.block().server, -1);
  const auto seen_by_b = live_blocks(domain, "bbbbbbbbbbbb");
  ASSERT_EQ(seen_by_b.size(), 1u);
  EXPECT_EQ(seen_by_b[0].run_id, "aaaaaaaaaaaa");
  EXPECT_EQ(seen_by_b[0].first, 0);
  EXPECT_EQ(seen_by_b[0].count, 5);
  EXPECT_EQ(seen_by_b[0].server, 0);
  a.reset();  // released: the next claim reuses the low ids
  IdClaim c(domain, 4, "cccccccccccc", -1, false);
  EXPECT_EQ(c.block().first, 0);
  EXPECT_EQ(live_blocks(domain, "cccccccccccc").size(), 1u);
}

TEST(ParticipantIds, BlockPastPort65535IsRefusedWithTheReason) {
  // Domain 232: user ports 65411 + 2 p, room for ids 0-62.
  EXPECT_NO_THROW(IdClaim(232, 63, "dddddddddddd", -1, false));
  try {
    IdClaim too_many(232, 64, "dddddddddddd", -1, false);
    FAIL() << "64 ids fit domain 232";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("would need port 65537 (> 65535)"), std::string::npos)
        << e.what();
  }
  EXPECT_EQ(metatraffic_port(1, 120), 7410 + 250 + 240);
  EXPECT_EQ(metatraffic_port(1, 125), metatraffic_port(2, 0));  // why locks are per port
}

/// Participant 7 of the block 5 ... 4 + count on domain 3.
ParticipantOptions block_member(int count) {
  ParticipantOptions o;
  o.domain_id = 3;
  o.participant_id = 7;
  o.peer_first = 5;
  o.peer_count = count;
  return o;
}

/// The ports of the initial peers, relative to domain 3's metatraffic port of id 0.
std::vector<std::uint32_t> initial_peer_offsets(const ParticipantOptions& o) {
  const auto qos = participant_qos(o);
  std::vector<std::uint32_t> out;
  for (const auto& l : qos.wire_protocol().builtin.initialPeersList) {
    out.push_back(l.port - (7400 + 250 * 3 + 10));
  }
  return out;
}

TEST(ParticipantIds, ExplicitIdsDiscoverByUnicastToTheBlockOnly) {
  ParticipantOptions o = block_member(4);
  const auto qos = participant_qos(o);
  EXPECT_EQ(qos.wire_protocol().participant_id, 7);
  EXPECT_TRUE(qos.wire_protocol().builtin.metatrafficMulticastLocatorList.empty());
  EXPECT_EQ(initial_peer_offsets(o), (std::vector<std::uint32_t>{10, 12, 16}));  // ids 5, 6, 8
  o.server_id = 5;
  const auto client = participant_qos(o);
  EXPECT_TRUE(client.wire_protocol().builtin.initialPeersList.empty());
  ASSERT_EQ(client.wire_protocol().builtin.discovery_config.m_DiscoveryServers.size(), 1u);
  o.server_id = 9;  // outside the block
  EXPECT_THROW(participant_qos(o), std::invalid_argument);
}

TEST(ParticipantIds, IdListsRoundTripAndBadOnesAreRefused) {
  EXPECT_EQ(parse_id_list("0-2,7,9-11"), (std::vector<int>{0, 1, 2, 7, 9, 10, 11}));
  EXPECT_EQ(parse_id_list("7,3,3,4"), (std::vector<int>{3, 4, 7}));
  EXPECT_EQ(format_id_list({11, 0, 2, 1, 7, 10, 9, 7}), "0-2,7,9-11");
  EXPECT_EQ(format_id_list({5}), "5");
  EXPECT_EQ(parse_id_list(format_id_list({4, 5, 6, 40, 41, 99})),
            (std::vector<int>{4, 5, 6, 40, 41, 99}));
  for (const char* bad : {"", "a", "3-", "-3", "5-2", "1,,2", "1,", "1-2-3", "2x"}) {
    EXPECT_THROW(parse_id_list(bad), std::invalid_argument) << bad;
  }
}

TEST(ParticipantIds, DiscoveryPeersNarrowTheAnnouncementsWithinTheBlock) {
  ParticipantOptions o = block_member(6);
  o.discovery_peers = {5, 7, 10};  // its own id is skipped
  EXPECT_EQ(initial_peer_offsets(o), (std::vector<std::uint32_t>{10, 20}));
  o.discovery_peers = {5, 11};  // 11 is past the block 5-10
  EXPECT_THROW(participant_qos(o), std::invalid_argument);
}

TEST(Participant, RejectsDomainOutOfRange) {
  ParticipantOptions o;
  o.domain_id = 233;
  EXPECT_THROW(Participant p(o), std::invalid_argument);
  EXPECT_THROW(parse_transport("tcp"), std::invalid_argument);
}

}  // namespace
}  // namespace formation::dds

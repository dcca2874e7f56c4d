#pragma once
/// Participant ids and ports on this host.
///
/// Fast DDS derives a participant's ports from its domain and participant id (RTPS port
/// mapping, below). Left to itself every process starts at id 0 and probes upwards until a port
/// is free: with 200 processes that is thousands of probes on the shared-memory port mutexes
/// (../shared/notes/fastdds-2.9.1.md, 2b). A run therefore claims a block of consecutive ids
/// on its domain, gives each of its processes one, and discovers by unicast to exactly those
/// ids. The claim is a set of lock files (one per id, flock held by the launcher for the whole
/// run, released by the kernel if it dies), so two runs on one domain never share an id, and
/// each can tell which other runs are live on its domain.

#include <string>
#include <vector>

namespace formation::dds {

/// RTPS port mapping (Fast DDS defaults): PB 7400, DG 250, PG 2, d1 10, d3 11.
inline constexpr long kPortBase = 7400;
inline constexpr long kDomainGain = 250;
inline constexpr long kParticipantGain = 2;
/// Ids one domain's port range holds before it runs into the next domain's (ids 0-119).
inline constexpr int kIdsPerDomain = static_cast<int>((kDomainGain - 11) / kParticipantGain + 1);
long metatraffic_port(int domain, int participant_id);  // 7410 + 250 d + 2 p
long user_port(int domain, int participant_id);         // 7411 + 250 d + 2 p

/// A run's block of participant ids on a domain, as its lock files record it.
struct IdBlock {
  int domain = 0;
  int first = 0;
  int count = 0;
  std::string run_id;
  int server = -1;  // participant id of the run's discovery server; -1: simple discovery
};

/// A claimed block (RAII: the locks are released and the files removed on destruction).
class IdClaim {
 public:
  /// Claims the lowest block of `count` consecutive ids on `domain` whose ids no other claim
  /// holds and whose ports no live process uses (`udp`: bound sockets on 127.0.0.1; otherwise:
  /// locked Fast DDS shared-memory ports). Throws std::runtime_error with the reason when none
  /// fits below port 65535.
  /// from_zero: the block must start at id 0 (a run on several hosts, whose guests find the
  /// launcher at id 0); throws if any of its ids is taken.
  IdClaim(int domain, int count, const std::string& run_id, int server_offset, bool udp,
          bool from_zero = false);
  ~IdClaim();
  IdClaim(const IdClaim&) = delete;
  IdClaim& operator=(const IdClaim&) = delete;

  const IdBlock& block() const { return block_; }

 private:
  IdBlock block_;
  std::vector<int> fds_;
  std::vector<std::string> paths_;
};

/// "0-2,7,9-11": ids as a sorted list of ranges (duplicates dropped). Throws
/// std::invalid_argument for anything else, naming the bad part.
std::vector<int> parse_id_list(const std::string& text);
std::string format_id_list(std::vector<int> ids);

/// The live runs' blocks on `domain` other than `own_run_id` (lock files held by a process).
std::vector<IdBlock> live_blocks(int domain, const std::string& own_run_id = "");

/// True if a live process uses that port on this host (udp: a bound 127.0.0.1 socket; shm: a
/// locked Fast DDS port, /dev/shm/fastrtps_port<P>_el).
bool port_in_use(long port, bool udp);

}  // namespace formation::dds

#include "dds/ids.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <sys/file.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <stdexcept>

namespace formation::dds {

namespace fs = std::filesystem;

long metatraffic_port(int domain, int participant_id) {
  return kPortBase + kDomainGain * domain + 10 + kParticipantGain * participant_id;
}

long user_port(int domain, int participant_id) {
  return kPortBase + kDomainGain * domain + 11 + kParticipantGain * participant_id;
}

std::vector<int> parse_id_list(const std::string& text) {
  std::vector<int> ids;
  if (text.empty() || text.back() == ',') {
    throw std::invalid_argument("participant ids must look like 0-2,7, got '" + text + "'");
  }
  std::stringstream in(text);
  std::string part;
  while (std::getline(in, part, ',')) {
    const auto dash = part.find('-');
    std::size_t used_a = 0, used_b = 0;
    int a = -1, b = -1;
    try {
      a = std::stoi(part.substr(0, dash), &used_a);
      b = dash == std::string::npos ? a : std::stoi(part.substr(dash + 1), &used_b);
    } catch (const std::exception&) {
      used_a = 0;
    }
    const bool whole = used_a == (dash == std::string::npos ? part.size() : dash) &&
                       (dash == std::string::npos || used_b == part.size() - dash - 1);
    if (!whole || a < 0 || b < a) {
      throw std::invalid_argument(
          "participant ids must look like 0-2,7 (ranges of ids >= 0), got '" + part + "' in '" +
          text + "'");
    }
    for (int id = a; id <= b; ++id) ids.push_back(id);
  }
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  return ids;
}

std::string format_id_list(std::vector<int> ids) {
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  std::string out;
  for (std::size_t i = 0; i < ids.size();) {
    std::size_t j = i;
    while (j + 1 < ids.size() && ids[j + 1] == ids[j] + 1) ++j;
    if (!out.empty()) out += ',';
    out += std::to_string(ids[i]);
    if (j > i) {
      out += '-';
      out += std::to_string(ids[j]);
    }
    i = j + 1;
  }
  return out;
}

namespace {

const char* const kLockDir = "/dev/shm";

/// One lock file per metatraffic port, not per (domain, id): a block of more than
/// kIdsPerDomain ids reaches into the next domain's ports, and a run there must see it.
std::string lock_path(int domain, int id) {
  return std::string(kLockDir) + "/formation_port" + std::to_string(metatraffic_port(domain, id));
}

/// Locks `path` exclusively without waiting; the open descriptor on success, -1 if another
/// process holds it. Retries when the file was removed between open and lock (its owner
/// released it), so the lock is always on the file the path names.
int try_lock(const std::string& path) {
  for (int attempt = 0; attempt < 8; ++attempt) {
    const int fd = open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
    if (fd < 0) throw std::runtime_error("cannot open " + path + ": " + std::strerror(errno));
    if (flock(fd, LOCK_EX | LOCK_NB) != 0) {
      close(fd);
      return -1;
    }
    struct stat held {
    }, named{};
    if (fstat(fd, &held) == 0 && stat(path.c_str(), &named) == 0 && held.st_ino == named.st_ino) {
      return fd;
    }
    close(fd);
  }
  return -1;
}

void release(int fd, const std::string& path) {
  unlink(path.c_str());  // before the unlock: nobody locks a file that is about to vanish
  flock(fd, LOCK_UN);
  close(fd);
}

std::string describe(const IdBlock& b) {
  std::ostringstream s;
  s << b.run_id << ' ' << b.domain << ' ' << b.first << ' ' << b.count << ' ' << b.server << '\n';
  return s.str();
}

bool udp_port_bound(long port) {
  const int fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return false;
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  const bool bound = bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0;
  close(fd);
  return bound;
}

bool shm_port_locked(long port) {
  const std::string path = std::string(kLockDir) + "/fastrtps_port" + std::to_string(port) + "_el";
  const int fd = open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  const bool locked = flock(fd, LOCK_SH | LOCK_NB) != 0;
  if (!locked) flock(fd, LOCK_UN);
  close(fd);
  return locked;
}

}  // namespace

bool port_in_use(long port, bool udp) { return udp ? udp_port_bound(port) : shm_port_locked(port); }

IdClaim::IdClaim(int domain, int count, const std::string& run_id, int server_offset, bool udp,
                 bool from_zero) {
  if (count <= 0) throw std::invalid_argument("a run needs at least one participant id");
  block_.domain = domain;
  block_.count = count;
  block_.run_id = run_id;
  int first = 0;
  while (true) {
    const int last = first + count - 1;
    if (user_port(domain, last) > 65535) {
      std::ostringstream why;
      why << count << " participants do not fit domain " << domain;
      if (first > 0) why << " beside the ids other processes use there (0-" << first - 1 << ")";
      why << ": participant id " << last << " would need port " << user_port(domain, last)
          << " (> 65535); use a lower --domain";
      throw std::runtime_error(why.str());
    }
    int taken = -1;  // the highest id of the candidate block that is not free
    for (int id = first; id <= last; ++id) {
      if (port_in_use(metatraffic_port(domain, id), udp) ||
          port_in_use(user_port(domain, id), udp)) {
        taken = id;
        break;
      }
      const int fd = try_lock(lock_path(domain, id));
      if (fd < 0) {
        taken = id;
        break;
      }
      fds_.push_back(fd);
      paths_.push_back(lock_path(domain, id));
    }
    if (taken < 0) break;
    for (std::size_t i = 0; i < fds_.size(); ++i) release(fds_[i], paths_[i]);
    fds_.clear();
    paths_.clear();
    if (from_zero) {
      throw std::runtime_error("participant id " + std::to_string(taken) + " of domain " +
                               std::to_string(domain) +
                               " is in use on this host (another run?); a run on several hosts "
                               "needs ids 0-" +
                               std::to_string(last) + ": give another --domain");
    }
    first = taken + 1;
  }
  block_.first = first;
  block_.server = server_offset >= 0 ? first + server_offset : -1;
  const std::string text = describe(block_);
  for (int fd : fds_) {
    if (ftruncate(fd, 0) != 0 || pwrite(fd, text.data(), text.size(), 0) < 0) {
      // No destructor runs for a constructor that throws: release the claim here.
      for (std::size_t i = 0; i < fds_.size(); ++i) release(fds_[i], paths_[i]);
      throw std::runtime_error("cannot write the participant-id lock files in /dev/shm");
    }
  }
}

IdClaim::~IdClaim() {
  for (std::size_t i = 0; i < fds_.size(); ++i) release(fds_[i], paths_[i]);
}

std::vector<IdBlock> live_blocks(int domain, const std::string& own_run_id) {
  std::vector<IdBlock> out;
  const std::string prefix = "formation_port";
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(kLockDir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind(prefix, 0) != 0) continue;
    const int fd = open(e.path().c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) continue;
    const bool held = flock(fd, LOCK_SH | LOCK_NB) != 0;
    if (!held) flock(fd, LOCK_UN);
    char text[256] = {};
    const ssize_t n = held ? pread(fd, text, sizeof text - 1, 0) : 0;
    close(fd);
    if (n <= 0) continue;
    IdBlock b;
    std::istringstream in(std::string(text, static_cast<std::size_t>(n)));
    if (!(in >> b.run_id >> b.domain >> b.first >> b.count >> b.server) || b.domain != domain ||
        b.run_id == own_run_id)
      continue;
    // One block per run: the largest (a guest of the run holds a block of one).
    bool seen = false;
    for (auto& o : out) {
      if (o.run_id != b.run_id) continue;
      seen = true;
      if (b.count > o.count) o = b;
    }
    if (!seen) out.push_back(b);
  }
  return out;
}

}  // namespace formation::dds

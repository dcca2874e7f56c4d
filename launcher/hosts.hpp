#pragma once
/// A run on several hosts (scenario hosts; docs/deployment.md, "Several hosts"): how
/// `formation join` on each other host meets the launcher, aligns its clock and hands back its
/// part of the run directory. Everything travels over DDS in the run-less partition
/// (Participant::join_publisher), since a joiner does not know the run id before it hears the
/// launcher:
///
///  1. The joiner announces itself to the launcher's participant (id 0 at the launcher's
///     address) and reads the run (kRunInfo on formation/join: run id, the resolved scenario,
///     every remote process's command line).
///  2. Clock probes (kClockProbe on formation/join_status, kClockReply back): the offset of
///     the joiner's CLOCK_REALTIME to the launcher's, NTP's estimate from the probe with the
///     shortest round trip. Its processes run their clock on CLOCK_REALTIME less that offset
///     (--clock-offset), so every stamp and the start instant are on the launcher's clock.
///  3. kJoined, then its processes start; they report to the launcher like local ones.
///  4. Each child's exit (kChildExit), then every file of its run directory on
///     formation/join_file (kFilesSent when done); the launcher writes them into its run
///     directory, acknowledges (kFilesReceived) and composes summary.json.

#include <cstdint>
#include <filesystem>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "dds/endpoint.hpp"
#include "formationPubSubTypes.h"

namespace formation::cli::hosts {

inline std::string join_topic() { return "formation/join"; }                // launcher -> joiners
inline std::string join_status_topic() { return "formation/join_status"; }  // joiners -> launcher
inline std::string join_file_topic() { return "formation/join_file"; }      // joiners -> launcher

/// Control.kind on formation/join.
/// (kFilesReceived and kStop: text names the host, "" all.)
enum class JoinCommand : std::uint32_t {
  kRunInfo = 100,     // text: {"run_id", "domain", "mode", "scenario", "children": [...], ...}
  kClockReply = 101,  // step: the probe; send_time_s: t3; text: "<host> <t1> <t2>"
  kFilesReceived = 102,
  kStop = 103,  // the run is over: stop the processes (SIGTERM after 1 s, as the launcher)
};
/// Status.state on formation/join_status (Status.name: the host).
enum class JoinState : std::uint32_t {
  kClockProbe = 100,  // step: probe number; send_time_s: the joiner's CLOCK_REALTIME
  kJoined = 101,      // text: {"offset_s", "rtt_s", "probes", "address", "processes"}
  kChildExit = 102,   // text: {"name", "pid", "status"} (a wait() status)
  kFilesSent = 103,   // text: {"files", "chunks"}
  kFailed = 104,      // text: why
};

/// Probes a joiner sends; the one with the shortest round trip gives the offset.
inline constexpr int kClockProbes = 16;
/// Bytes of a file per sample on formation/join_file (one UDP datagram).
inline constexpr std::size_t kChunkBytes = 32000;

/// CLOCK_REALTIME in seconds.
double realtime_now_s();

/// NTP's offset and delay from one probe: t1 sent (joiner), t2 received and t3 answered
/// (launcher), t4 answer received (joiner).
struct ClockSample {
  double offset_s = 0.0;  // joiner's clock minus the launcher's
  double rtt_s = 0.0;
};
ClockSample clock_sample(double t1, double t2, double t3, double t4);

/// QoS of the join topics: reliable, keep all, transient local.
dds::EndpointQos join_qos(int hosts);

/// The launcher's kRunInfo text (a JSON object), read with participant p (in the run-less
/// partition); "" if none came within timeout_s.
std::string await_run_info(dds::Participant& p, double timeout_s);

/// Sends every file under `dir` (but scenario.yaml, which the launcher wrote itself) on
/// formation/join_file as host `host`; returns {"files", "chunks"}. Throws std::runtime_error
/// if a file cannot be read or the middleware refuses a chunk.
nlohmann::json send_files(dds::Writer<msg::StatusPubSubType>& writer, const std::string& host,
                          const std::filesystem::path& dir);

/// Collects the chunks of formation/join_file into `dir` (thread-safe: the reader's callback
/// adds, the launcher asks). A file is written once all its chunks are in.
class FileSink {
 public:
  explicit FileSink(std::filesystem::path dir) : dir_(std::move(dir)) {}
  void add(const msg::Status& chunk);
  /// Files of `host` written so far, and chunks received.
  int files_of(const std::string& host) const;
  long chunks_of(const std::string& host) const;

 private:
  struct Partial {
    std::vector<std::string> parts;
    std::vector<bool> got;
    std::size_t have = 0;
  };
  std::filesystem::path dir_;
  mutable std::mutex mutex_;
  std::map<std::string, Partial> partial_;  // host/path -> chunks so far
  std::map<std::string, int> files_;
  std::map<std::string, long> chunks_;
};

}  // namespace formation::cli::hosts

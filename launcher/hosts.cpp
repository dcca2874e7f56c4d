#include "launcher/hosts.hpp"

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <ctime>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace formation::cli::hosts {

namespace fs = std::filesystem;

double realtime_now_s() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

ClockSample clock_sample(double t1, double t2, double t3, double t4) {
  // RFC 5905 section 8: theta = ((t2 - t1) + (t3 - t4)) / 2 is the server's clock minus the
  // client's; delta = (t4 - t1) - (t3 - t2).
  return {-0.5 * ((t2 - t1) + (t3 - t4)), (t4 - t1) - (t3 - t2)};
}

std::string await_run_info(dds::Participant& p, double timeout_s) {
  std::mutex mutex;
  std::condition_variable cv;
  std::string text;
  dds::Reader<msg::ControlPubSubType> reader(
      p, join_topic(), join_qos(8),
      [&](const msg::Control& c, const auto&) {
        if (c.kind() != static_cast<std::uint32_t>(JoinCommand::kRunInfo)) return;
        std::lock_guard<std::mutex> lock(mutex);
        text = c.text();
        cv.notify_all();
      },
      true);
  std::unique_lock<std::mutex> lock(mutex);
  cv.wait_for(lock, std::chrono::duration<double>(timeout_s), [&] { return !text.empty(); });
  return text;
}

dds::EndpointQos join_qos(int hosts) {
  dds::EndpointQos q = dds::control_qos(hosts + 2);
  q.allocated_samples = 8;
  return q;
}

nlohmann::json send_files(dds::Writer<msg::StatusPubSubType>& writer, const std::string& host,
                          const fs::path& dir) {
  int files = 0;
  long chunks = 0;
  std::vector<fs::path> paths;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.is_regular_file() && e.path().filename() != "scenario.yaml") paths.push_back(e.path());
  }
  std::sort(paths.begin(), paths.end());
  for (const fs::path& p : paths) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream text;
    text << in.rdbuf();
    const std::string data = text.str();
    if (!in && !in.eof()) throw std::runtime_error("cannot read " + p.string());
    if (data.find('\0') != std::string::npos) {  // a CDR string ends at the first NUL
      throw std::runtime_error(p.string() + " is not a text file (it holds a NUL byte)");
    }
    const std::string rel = fs::relative(p, dir).string();
    const std::size_t n = std::max<std::size_t>(1, (data.size() + kChunkBytes - 1) / kChunkBytes);
    for (std::size_t k = 0; k < n; ++k) {
      msg::Status s;
      s.name(host);
      s.robot_id(static_cast<std::uint32_t>(n));  // chunks of this file
      s.step(static_cast<long long>(k));
      s.text(rel + "\n" + data.substr(k * kChunkBytes, kChunkBytes));
      if (!writer.write(s)) throw std::runtime_error("the middleware refused a chunk of " + rel);
      ++chunks;
    }
    ++files;
  }
  return {{"files", files}, {"chunks", chunks}};
}

void FileSink::add(const msg::Status& chunk) {
  const std::string& text = chunk.text();
  const auto nl = text.find('\n');
  if (nl == std::string::npos) return;
  const fs::path rel = text.substr(0, nl);
  // Only paths below the run directory: no absolute path, no "..".
  if (rel.empty() || rel.is_absolute()) return;
  for (const auto& part : rel) {
    if (part == "..") return;
  }
  const std::size_t n = chunk.robot_id();
  const auto k = static_cast<std::size_t>(chunk.step());
  if (n == 0 || k >= n) return;
  std::lock_guard<std::mutex> lock(mutex_);
  ++chunks_[chunk.name()];
  Partial& p = partial_[chunk.name() + "/" + rel.string()];
  if (p.parts.size() != n) p = Partial{std::vector<std::string>(n), std::vector<bool>(n), 0};
  if (p.got[k]) return;  // (reliable delivery repeats nothing; a resent file would)
  p.got[k] = true;
  p.parts[k] = text.substr(nl + 1);
  if (++p.have < n) return;
  const fs::path out = dir_ / rel;
  fs::create_directories(out.parent_path());
  std::ofstream f(out, std::ios::binary);
  for (const std::string& part : p.parts) f << part;
  ++files_[chunk.name()];
  partial_.erase(chunk.name() + "/" + rel.string());
}

int FileSink::files_of(const std::string& host) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = files_.find(host);
  return it == files_.end() ? 0 : it->second;
}

long FileSink::chunks_of(const std::string& host) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = chunks_.find(host);
  return it == chunks_.end() ? 0 : it->second;
}

}  // namespace formation::cli::hosts

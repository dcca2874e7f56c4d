#include "launcher/join.hpp"

#include <arpa/inet.h>
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <mutex>
#include <thread>

#include "dds/endpoint.hpp"
#include "dds/participant.hpp"
#include "dds/topics.hpp"
#include "formationPubSubTypes.h"
#include "launcher/commands.hpp"
#include "launcher/hosts.hpp"
#include "launcher/supervisor.hpp"
#include "process/node.hpp"
#include "scenario/scenario.hpp"

namespace formation::cli {

namespace fs = std::filesystem;
using hosts::JoinCommand;
using hosts::JoinState;

namespace {

bool is_ipv4(const std::string& text) {
  in_addr a{};
  return inet_pton(AF_INET, text.c_str(), &a) == 1;
}

/// What the launcher said on formation/join, gathered by the reader's callback.
struct Inbox {
  std::mutex mutex;
  std::condition_variable cv;
  std::string run_info;
  std::map<long long, std::pair<double, double>> replies;  // probe -> (t2, t3)
  std::map<long long, double> reply_seen;                  // probe -> t4
  bool files_received = false;
  bool stop = false;
  std::string host;  // this host's name, once known (the replies to keep)
};

class Joiner {
 public:
  explicit Joiner(const JoinOptions& o) : o_(o) {}

  int run() {
    if (!is_ipv4(o_.launcher) || !is_ipv4(o_.address)) {
      std::fprintf(stderr, "formation join: --launcher and --address must be IPv4 addresses\n");
      return kExitBadInput;
    }
    process::install_signal_handlers();
    dds::ParticipantOptions po;
    po.domain_id = o_.domain;
    po.transport = dds::Transport::kUdp;
    po.name = "join@" + o_.address;
    po.address = o_.address;
    po.id_addresses = {{0, o_.launcher}};  // the launcher is participant 0 of a hosts run
    if (o_.server) {                       // ... and then the run's discovery server
      po.server_id = 0;
      po.server_key = "domain-" + std::to_string(o_.domain);
    }
    try {
      participant_ = std::make_unique<dds::Participant>(po);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "formation join: %s\n", e.what());
      return kExitFailure;
    }
    const dds::EndpointQos q = hosts::join_qos(8);
    status_ = std::make_unique<dds::Writer<msg::StatusPubSubType>>(
        *participant_, hosts::join_status_topic(), q, true);
    files_ = std::make_unique<dds::Writer<msg::StatusPubSubType>>(
        *participant_, hosts::join_file_topic(), q, true);
    commands_ = std::make_unique<dds::Reader<msg::ControlPubSubType>>(
        *participant_, hosts::join_topic(), q,
        [this](const msg::Control& c, const auto&) { on_command(c); }, true);

    if (const int code = await_run(); code >= 0) return code;
    if (const int code = measure_clock(); code >= 0) return code;
    return supervise();
  }

 private:
  void on_command(const msg::Control& c) {
    const double t4 = hosts::realtime_now_s();
    std::lock_guard<std::mutex> lock(inbox_.mutex);
    switch (static_cast<JoinCommand>(c.kind())) {
      case JoinCommand::kRunInfo:
        inbox_.run_info = c.text();
        break;
      case JoinCommand::kClockReply: {
        // "<host> <t1> <t2>": ours only (the history holds every host's replies).
        char name[128] = {0};
        double t1 = 0.0, t2 = 0.0;
        if (std::sscanf(c.text().c_str(), "%127s %lf %lf", name, &t1, &t2) == 3 &&
            name == inbox_.host) {
          inbox_.replies[c.step()] = {t2, c.send_time_s()};
          inbox_.reply_seen[c.step()] = t4;
        }
        break;
      }
      case JoinCommand::kFilesReceived:
        if (c.text().empty() || c.text() == inbox_.host) inbox_.files_received = true;
        break;
      case JoinCommand::kStop:
        inbox_.stop = true;
        break;
    }
    inbox_.cv.notify_all();
  }

  void report(JoinState state, const std::string& text, long long step = 0, double t = 0.0) {
    msg::Status s;
    s.name(host_);
    s.state(static_cast<std::uint32_t>(state));
    s.step(step);
    s.send_time_s(t);
    s.text(text);
    status_->write(s);
  }

  /// The launcher's description of the run; this host's entry in its scenario.
  int await_run() {
    if (!o_.quiet) {
      std::printf("formation join: waiting for the launcher at %s (domain %d)\n",
                  o_.launcher.c_str(), o_.domain);
      std::fflush(stdout);
    }
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::duration<double>(o_.timeout_s);
    std::unique_lock<std::mutex> lock(inbox_.mutex);
    while (inbox_.run_info.empty()) {
      if (process::signal_received()) return 130;
      if (std::chrono::steady_clock::now() > deadline) {
        std::fprintf(stderr, "formation join: no launcher at %s on domain %d within %.0f s\n",
                     o_.launcher.c_str(), o_.domain, o_.timeout_s);
        return kExitFailure;
      }
      inbox_.cv.wait_for(lock, std::chrono::milliseconds(100));
    }
    info_ = nlohmann::json::parse(inbox_.run_info, nullptr, false);
    lock.unlock();
    if (info_.is_discarded() || !info_.contains("scenario")) {
      std::fprintf(stderr, "formation join: the launcher's run description is not readable\n");
      return kExitFailure;
    }
    const std::string run_dir = info_.value("run_dir", std::string("run"));
    // The scenario's hosts: which of them this is.
    const fs::path probe_dir = fs::path(o_.out) / (run_dir + ".join");
    fs::create_directories(probe_dir);
    {
      std::ofstream out(probe_dir / "scenario.yaml");
      out << info_["scenario"].get<std::string>();
    }
    try {
      sc_ = scenario::load_scenario((probe_dir / "scenario.yaml").string());
    } catch (const std::exception& e) {
      std::fprintf(stderr, "formation join: the run's scenario: %s\n", e.what());
      return kExitFailure;
    }
    std::string known;
    for (const auto& h : sc_.hosts) {
      if (h.address == o_.address) host_ = h.name;
      known += (known.empty() ? "" : ", ") + h.name + " " + h.address;
    }
    {
      std::lock_guard<std::mutex> lock(inbox_.mutex);
      inbox_.host = host_;
    }
    if (host_.empty()) {
      std::fprintf(stderr, "formation join: run %s has no host at %s (its hosts: %s)\n",
                   info_.value("run_id", std::string()).c_str(), o_.address.c_str(), known.c_str());
      return kExitBadInput;
    }
    dir_ = fs::path(o_.out) / (run_dir + "@" + host_);
    fs::create_directories(dir_ / "logs");
    fs::rename(probe_dir / "scenario.yaml", dir_ / "scenario.yaml");
    fs::remove_all(probe_dir);
    if (!o_.quiet) {
      std::printf("formation join: run %s on domain %d: this is host %s; writing %s\n",
                  info_.value("run_id", std::string()).c_str(), o_.domain, host_.c_str(),
                  dir_.c_str());
      std::fflush(stdout);
    }
    return -1;
  }

  /// NTP-style probes; the offset of the one with the shortest round trip.
  int measure_clock() {
    std::map<long long, double> sent;
    for (int k = 0; k < hosts::kClockProbes; ++k) {
      sent[k] = hosts::realtime_now_s();
      report(JoinState::kClockProbe, "", k, sent[k]);
      std::unique_lock<std::mutex> lock(inbox_.mutex);
      inbox_.cv.wait_for(lock, std::chrono::seconds(2),
                         [&] { return inbox_.replies.count(k) > 0; });
      lock.unlock();
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    std::lock_guard<std::mutex> lock(inbox_.mutex);
    int replies = 0;
    for (const auto& [k, t23] : inbox_.replies) {
      auto it = sent.find(k);
      if (it == sent.end()) continue;
      const hosts::ClockSample c =
          hosts::clock_sample(it->second, t23.first, t23.second, inbox_.reply_seen[k]);
      if (replies++ == 0 || c.rtt_s < best_.rtt_s) best_ = c;
    }
    if (replies == 0) {
      report(JoinState::kFailed, "no answer to its clock probes");
      std::fprintf(stderr, "formation join: the launcher answered none of %d clock probes\n",
                   hosts::kClockProbes);
      return kExitFailure;
    }
    probes_ = replies;
    return -1;
  }

  std::vector<Child> children() const {
    std::vector<Child> out;
    const fs::path bin = executable_dir();
    char offset[64];
    std::snprintf(offset, sizeof offset, "%.9f", best_.offset_s);
    for (const auto& c : info_["children"]) {
      if (c.value("host", std::string()) != host_) continue;
      Child child{c.value("name", std::string()), c["args"].get<std::vector<std::string>>()};
      child.args[0] = (bin / child.args[0]).string();
      for (std::size_t k = 0; k < child.args.size(); ++k) {
        std::string& a = child.args[k];
        if (a == "{scenario}") a = (dir_ / "scenario.yaml").string();
        if (a == "{run_dir}") a = dir_.string();
        if (a == "--clock-offset" && k + 1 < child.args.size()) child.args[k + 1] = offset;
      }
      out.push_back(std::move(child));
    }
    return out;
  }

  /// Starts this host's processes, reports their exits, stops them when the launcher says so,
  /// then sends their files.
  int supervise() {
    std::vector<Child> mine = children();
    nlohmann::json names = nlohmann::json::array();
    for (const Child& c : mine) names.push_back(c.name);
    const bool monitor_here =
        std::any_of(mine.begin(), mine.end(), [](const Child& c) { return c.name == "monitor"; });
    Supervisor sup(dir_ / "logs", 0, 0,
                   monitor_here && !info_.value("quiet", false) && !o_.quiet ? "monitor" : "");
    report(JoinState::kJoined, nlohmann::json{{"offset_s", best_.offset_s},
                                              {"rtt_s", best_.rtt_s},
                                              {"probes", probes_},
                                              {"address", o_.address},
                                              {"processes", names}}
                                   .dump());
    if (!o_.quiet) {
      std::printf(
          "formation join: clock offset to the launcher %+.3f ms (round trip %.3f ms, %d "
          "probes); starting %zu processes\n",
          1e3 * best_.offset_s, 1e3 * best_.rtt_s, probes_, mine.size());
      std::fflush(stdout);
    }
    if (!sup.spawn_all(std::move(mine), 16, 0.05)) {
      report(JoinState::kFailed, std::string("cannot fork: ") + std::strerror(errno));
      return kExitFailure;
    }
    double stop_at = -1.0;
    bool termed = false;
    while (true) {
      for (Child* c : sup.reap()) {
        report(JoinState::kChildExit,
               nlohmann::json{{"name", c->name}, {"pid", c->pid}, {"status", c->status}}.dump());
      }
      if (sup.all_exited()) break;
      const double now = process::run_clock_s();
      bool stop = false;
      {
        std::lock_guard<std::mutex> lock(inbox_.mutex);
        stop = inbox_.stop;
      }
      if ((stop || process::signal_received()) && stop_at < 0.0) stop_at = now;
      if (stop_at >= 0.0 && now - stop_at > 1.0 && !termed) {
        sup.signal_all(SIGTERM);
        termed = true;
      }
      if (stop_at >= 0.0 && now - stop_at > 10.0) sup.signal_all(SIGKILL);
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    nlohmann::json sent;
    try {
      sent = hosts::send_files(*files_, host_, dir_);
    } catch (const std::exception& e) {
      report(JoinState::kFailed, e.what());
      std::fprintf(stderr, "formation join: %s\n", e.what());
      return kExitFailure;
    }
    report(JoinState::kFilesSent, sent.dump());
    std::unique_lock<std::mutex> lock(inbox_.mutex);
    if (!inbox_.cv.wait_for(lock, std::chrono::seconds(90),
                            [&] { return inbox_.files_received; })) {
      std::fprintf(stderr,
                   "formation join: the launcher did not confirm this host's %d files within "
                   "90 s (they are in %s)\n",
                   sent.value("files", 0), dir_.c_str());
      return kExitFailure;
    }
    if (!o_.quiet) {
      std::printf("formation join: the launcher has this host's %d files; done\n",
                  sent.value("files", 0));
    }
    return kExitOk;
  }

  const JoinOptions& o_;
  Inbox inbox_;
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Writer<msg::StatusPubSubType>> status_, files_;
  std::unique_ptr<dds::Reader<msg::ControlPubSubType>> commands_;
  nlohmann::json info_;
  scenario::Scenario sc_;
  std::string host_;
  fs::path dir_;
  hosts::ClockSample best_;
  int probes_ = 0;
};

}  // namespace

int run_join(const JoinOptions& o) { return Joiner(o).run(); }

}  // namespace formation::cli

#include "launcher/fault.hpp"

#include <chrono>
#include <cstdio>
#include <set>
#include <thread>

#include "dds/endpoint.hpp"
#include "dds/participant.hpp"
#include "dds/topics.hpp"
#include "formationPubSubTypes.h"
#include "launcher/commands.hpp"
#include "launcher/hosts.hpp"
#include "process/node.hpp"
#include "scenario/fault.hpp"
#include "scenario/scenario.hpp"

namespace formation::cli {

int run_fault(const FaultOptions& o) {
  scenario::FaultCommand f;
  f.kind = o.kind;
  if (o.link != "all") {
    const auto dash = o.link.find('-');
    try {
      if (dash == std::string::npos) throw std::invalid_argument("no '-'");
      f.from = std::stol(o.link.substr(0, dash));
      f.to = std::stol(o.link.substr(dash + 1));
    } catch (const std::exception&) {
      std::fprintf(stderr, "formation fault: --link must be FROM-TO (e.g. 1-2) or all, got '%s'\n",
                   o.link.c_str());
      return kExitBadInput;
    }
  }
  f.clear = o.clear;
  if (o.drop >= 0.0) f.loss_p = o.drop;
  if (o.delay_s >= 0.0) f.delay_s = o.delay_s;
  if (o.jitter_s >= 0.0) f.jitter_s = o.jitter_s;
  if (o.down) f.down = true;
  if (o.up) f.down = false;
  if (!f.changes_anything()) {
    std::fprintf(stderr,
                 "formation fault: nothing to change: give --drop, --delay, --jitter, --down, --up "
                 "or --clear\n");
    return kExitBadInput;
  }
  try {
    f = scenario::FaultCommand::parse(f.to_text());  // the receivers' validation, here first
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "formation fault: %s\n", e.what());
    return kExitBadInput;
  }

  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::duration<double>(o.timeout_s);
  dds::ParticipantOptions po;
  po.domain_id = o.domain;
  po.transport = dds::parse_transport(o.transport);
  po.name = "formation-fault";
  po.run_id = o.run_id;
  po.security_dir = o.security_dir;
  po.ros2_naming = o.naming == "ros2";
  po.lan_interface = o.interface;
  if (o.launcher.empty() != o.address.empty()) {
    std::fprintf(stderr, "formation fault: --launcher and --address go together\n");
    return kExitBadInput;
  }
  if (o.server && o.launcher.empty()) {
    std::fprintf(stderr,
                 "formation fault: --discovery-server is for a run on several hosts (with "
                 "--launcher and --address)\n");
    return kExitBadInput;
  }
  std::unique_ptr<dds::IdClaim> own_id;  // shm/udp: this tool's participant id, a guest's
  std::unique_ptr<dds::Participant> join;  // a run on several hosts: where the run is learnt
  int expected = 0;                        // the run's processes, when known
  if (!o.launcher.empty()) {
    // The launcher is participant 0 at its address; it says which run, and where each
    // process is (the scenario's hosts).
    dds::ParticipantOptions jo;
    jo.domain_id = o.domain;
    jo.transport = dds::Transport::kUdp;
    jo.name = "formation-fault";
    jo.address = o.address;
    jo.id_addresses = {{0, o.launcher}};
    if (o.server) {
      jo.server_id = 0;
      jo.server_key = "domain-" + std::to_string(o.domain);
    }
    join = std::make_unique<dds::Participant>(jo);
    const std::string text = hosts::await_run_info(*join, o.timeout_s);
    const nlohmann::json info = nlohmann::json::parse(text, nullptr, false);
    if (text.empty() || info.is_discarded()) {
      std::fprintf(stderr, "formation fault: no launcher at %s on domain %d within %.0f s\n",
                   o.launcher.c_str(), o.domain, o.timeout_s);
      return kExitFailure;
    }
    scenario::Scenario sc;
    try {
      sc = scenario::parse_scenario(info.value("scenario", std::string()), "run.yaml");
    } catch (const std::exception& e) {
      std::fprintf(stderr, "formation fault: the run's scenario: %s\n", e.what());
      return kExitFailure;
    }
    if (!o.run_id.empty() && o.run_id != info.value("run_id", std::string())) {
      std::fprintf(stderr, "formation fault: the launcher at %s runs %s, not %s\n",
                   o.launcher.c_str(), info.value("run_id", std::string()).c_str(),
                   o.run_id.c_str());
      return kExitBadInput;
    }
    po.transport = dds::Transport::kUdp;
    po.run_id = info.value("run_id", std::string());
    po.address = o.address;
    po.id_addresses = process::layout_addresses(sc, info["block"].value("first", 0),
                                                info["block"].value("count", 0));
    po.ros2_naming = sc.dds_naming == "ros2";
    if (o.server) {
      po.server_id = 0;
      po.server_key = jo.server_key;
    }
    expected = static_cast<int>(2 * sc.robot_count + 2);
  } else if (po.transport != dds::Transport::kLan) {
    // A run on shm/udp holds a block of participant ids on its domain; its lock files name it.
    std::vector<dds::IdBlock> runs;
    while (std::chrono::steady_clock::now() < deadline) {
      runs.clear();
      for (const auto& b : dds::live_blocks(o.domain)) {
        if (o.run_id.empty() || b.run_id == o.run_id) runs.push_back(b);
      }
      if (!runs.empty()) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    if (runs.size() != 1) {
      std::string list;
      for (const auto& r : runs) list += " " + r.run_id;
      std::fprintf(stderr, "formation fault: %s on domain %d (%s) within %.0f s%s%s\n",
                   runs.empty() ? "no run found" : "several runs found", o.domain,
                   o.transport.c_str(), o.timeout_s,
                   runs.empty() ? "" : "; give --run-id:", list.c_str());
      return runs.empty() ? kExitFailure : kExitBadInput;
    }
    own_id = std::make_unique<dds::IdClaim>(o.domain, 1, runs[0].run_id, -1,
                                            po.transport == dds::Transport::kUdp);
    const bool ros2 = po.ros2_naming;
    po = dds::guest_options(runs[0], own_id->block().first, po.transport, po.name);
    po.security_dir = o.security_dir;
    po.ros2_naming = ros2;
    expected = po.peer_count - 1;
  } else if (po.run_id.empty()) {
    // lan: find the run by discovery (the participants of a run announce its id).
    po.run_id = "formation-fault-probe";
    dds::Participant probe(po);
    std::set<std::string> runs;
    auto settle = std::chrono::steady_clock::now();
    while (std::chrono::steady_clock::now() < deadline) {
      const auto seen = probe.foreign_runs();
      if (seen.size() != runs.size()) {
        runs = seen;
        settle = std::chrono::steady_clock::now();
      }
      if (!runs.empty() &&
          std::chrono::steady_clock::now() - settle > std::chrono::milliseconds(500))
        break;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    if (runs.size() != 1) {
      std::string list;
      for (const auto& r : runs) list += " " + r;
      std::fprintf(stderr, "formation fault: %s on domain %d (%s) within %.0f s; give --run-id%s\n",
                   runs.empty() ? "no run found" : "several runs found", o.domain,
                   o.transport.c_str(), o.timeout_s, runs.empty() ? "" : (":" + list).c_str());
      return runs.empty() ? kExitFailure : kExitBadInput;
    }
    po.run_id = *runs.begin();
  }
  dds::Participant participant(po);
  dds::Writer<msg::ControlPubSubType> writer(participant, dds::control_topic(),
                                             dds::control_qos(2048));
  // Every process of a run reads the control topic: wait for them to match (bounded). On
  // shm/udp the run's block says how many there are (all its ids but the launcher's); the
  // command must not go out before the last of them matched, since this writer is gone soon
  // after and a late reader would never get it. (A process that died keeps that count from
  // being reached: the command then goes to the others at the timeout.)
  int matched = 0;
  auto settle = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() < deadline) {
    if (writer.matched() != matched) {
      matched = writer.matched();
      settle = std::chrono::steady_clock::now();
    }
    if (expected > 0 && matched >= expected) break;
    // lan: matched and no new reader for 300 ms, discovery has settled.
    if (expected == 0 && matched > 0 &&
        std::chrono::steady_clock::now() - settle > std::chrono::milliseconds(300))
      break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (expected > 0 && matched < expected && matched > 0) {
    std::fprintf(stderr,
                 "formation fault: only %d of the run's %d processes matched within %.0f s; "
                 "sending to those\n",
                 matched, expected, o.timeout_s);
  }
  if (matched == 0) {
    std::fprintf(stderr, "formation fault: no process of run %s on domain %d (%s) within %.0f s\n",
                 po.run_id.c_str(), o.domain, o.transport.c_str(), o.timeout_s);
    return kExitFailure;
  }
  msg::Control c;
  c.robot_id(dds::kLeaderId);
  c.kind(static_cast<std::uint32_t>(process::ControlKind::kFault));
  c.send_time_s(process::run_clock_s());
  c.text(f.to_text());
  c.source("formation fault");
  if (!writer.write(c)) {
    std::fprintf(stderr, "formation fault: the middleware refused the command\n");
    return kExitFailure;
  }
  writer.get()->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(5, 0));
  std::printf("formation fault: sent to %d processes of run %s on domain %d: %s\n", matched,
              po.run_id.c_str(), o.domain, f.describe().c_str());
  return kExitOk;
}

}  // namespace formation::cli

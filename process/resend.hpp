#pragma once
/// Lockstep recovery of a lost sample (docs/lockstep-protocol.md "Recovery"): a process asks
/// the writers of its missing inputs for exactly those samples, on per-process request topics
/// formation/resend/<owner> (so requests follow the data graph, not every process); each
/// process answers the requests for its own outputs from its history.

#include <spdlog/spdlog.h>

#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "dds/endpoint.hpp"
#include "formationPubSubTypes.h"
#include "process/node.hpp"

namespace formation::process {

inline std::string resend_topic(const std::string& owner) { return "formation/resend/" + owner; }

/// Counts the calls of a wait's callback (one every lockstep::kRequestAfterS) for the step it
/// waits on: the blanket re-send is due every kResendAfterS / kRequestAfterS calls.
class WaitTicker {
 public:
  /// True when this call is a multiple of `every` calls into the wait for `step`.
  bool tick(long long step, int every) {
    if (step != step_) {
      step_ = step;
      calls_ = 0;
    }
    return ++calls_ % every == 0;
  }

 private:
  long long step_ = -1;
  int calls_ = 0;
};

/// One input a process waits for: the sample (or batch, by its first step) `step` of `topic`,
/// written by process `owner`.
struct Wanted {
  std::string owner;
  std::string topic;
  long long step;
};

class ResendChannel {
 public:
  /// Reads the requests for this process's outputs; writes requests to `owners` (the processes
  /// whose outputs it reads).
  ResendChannel(Node& node, const std::vector<std::string>& owners) : node_(node) {
    const dds::EndpointQos qos = node.request_qos();
    reader_ = std::make_unique<dds::Reader<msg::ControlPubSubType>>(
        node.participant(), resend_topic(node.name()), qos,
        [this](const msg::Control& c, const auto&) {
          {
            std::lock_guard<std::mutex> lock(mutex_);
            requests_.push_back({c.text(), c.step()});
          }
          node_.notify();
        });
    for (const std::string& owner : owners) {
      if (writers_.count(owner) == 0) {
        writers_[owner] = std::make_unique<dds::Writer<msg::ControlPubSubType>>(
            node.participant(), resend_topic(owner), qos);
      }
    }
  }

  /// Asks `owner` for its sample of `step` on `topic`.
  void request(const std::string& owner, const std::string& topic, long long step) {
    auto it = writers_.find(owner);
    if (it == writers_.end()) return;
    msg::Control c;
    c.robot_id(0);
    c.kind(static_cast<std::uint32_t>(ControlKind::kResendRequest));
    c.step(step);
    c.send_time_s(run_clock_s());
    c.text(topic);
    it->second->write(c);
    ++asked_;
  }
  void request(const Wanted& w) { request(w.owner, w.topic, w.step); }

  /// The requests received since the last call.
  std::vector<ResendRequest> take() {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<ResendRequest> out;
    out.swap(requests_);
    return out;
  }
  long asked() const { return asked_; }

 private:
  Node& node_;
  std::unique_ptr<dds::Reader<msg::ControlPubSubType>> reader_;
  std::map<std::string, std::unique_ptr<dds::Writer<msg::ControlPubSubType>>> writers_;
  std::mutex mutex_;
  std::vector<ResendRequest> requests_;
  long asked_ = 0;
};

}  // namespace formation::process

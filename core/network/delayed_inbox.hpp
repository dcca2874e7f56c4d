#pragma once
/// Receive side of one link in simulated time: messages enter with their link decision and
/// leave when their delivery time has come; the receiver uses the newest delivered message
/// (highest sequence number), holding it until a newer one arrives. Counts what a link-stats
/// report needs. Header-only template: T is any copyable message.

#include <cstdint>
#include <deque>
#include <optional>

#include "core/network/link_model.hpp"

namespace formation {

struct LinkCounters {
  std::uint64_t sent = 0;       // messages offered to the link
  std::uint64_t delivered = 0;  // messages that reached the receiver
  std::uint64_t dropped = 0;    // lost (loss model or outage)
  std::uint64_t delayed = 0;    // delivered later than the step they were sent in
  std::uint64_t stale_skipped = 0;  // delivered but superseded by a newer message before use
};

template <class T>
class DelayedInbox {
 public:
  struct Entry {
    std::uint64_t seq;
    double send_time_s;
    double delivery_time_s;
    T message;
  };

  /// Offers message `seq` sent at send_time_s through the link.
  void push(LinkModel& link, std::uint64_t seq, double send_time_s, const T& message) {
    ++counters_.sent;
    const LinkDecision d = link.decide(seq, send_time_s);
    if (!d.delivered) {
      ++counters_.dropped;
      return;
    }
    pending_.push_back({seq, send_time_s, d.delivery_time_s, message});
  }

  /// Delivers everything due by now_s (with a tolerance of 1e-9 s for step arithmetic) and
  /// returns the newest message delivered so far, if any. delayed counts deliveries with
  /// delivery time past their send step, i.e. delivery_time > send_time + 1e-9.
  const Entry* newest_at(double now_s) {
    for (auto it = pending_.begin(); it != pending_.end();) {
      if (it->delivery_time_s <= now_s + 1e-9) {
        ++counters_.delivered;
        if (it->delivery_time_s > it->send_time_s + 1e-9) ++counters_.delayed;
        if (!newest_ || it->seq > newest_->seq) {
          if (newest_) ++counters_.stale_skipped;
          newest_ = *it;
        } else {
          ++counters_.stale_skipped;  // arrived after a newer one (reordered): not used
        }
        it = pending_.erase(it);
      } else {
        ++it;
      }
    }
    return newest_ ? &*newest_ : nullptr;
  }

  const LinkCounters& counters() const { return counters_; }

 private:
  std::deque<Entry> pending_;
  std::optional<Entry> newest_;
  LinkCounters counters_;
};

}  // namespace formation

#pragma once
/// Receive side of one link in simulated time: messages enter with their link decision and
/// leave when their delivery time has come; the receiver uses the newest delivered message
/// (highest sequence number), holding it until a newer one arrives. Counts what a link-stats
/// report needs. Header-only template: T is any copyable message.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>
#include <utility>

#include "core/network/link_model.hpp"

namespace formation {

/// Per-link message counts. At any time sent == delivered + dropped + pending, where pending
/// is DelayedInbox::pending(); delayed and stale_skipped are subsets of delivered.
struct LinkCounters {
  std::uint64_t sent = 0;           // messages offered to the link
  std::uint64_t delivered = 0;      // messages whose delivery time has come
  std::uint64_t dropped = 0;        // lost (loss model or outage)
  std::uint64_t delayed = 0;        // delivered with delivery_time_s > send_time_s + 1e-9
  std::uint64_t stale_skipped = 0;  // delivered after a higher seq (reordered): never used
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

  /// Offers message `seq` sent at send_time_s [s] through the link (which decides its fate).
  /// Messages of one link are pushed in increasing seq, as LinkModel::decide requires.
  void push(LinkModel& link, std::uint64_t seq, double send_time_s, const T& message) {
    ++counters_.sent;
    const LinkDecision d = link.decide(seq, send_time_s);
    // A non-finite delivery time (non-finite send time) could never be ordered or delivered.
    if (!d.delivered || !std::isfinite(d.delivery_time_s)) {
      ++counters_.dropped;
      return;
    }
    // pending_ stays sorted by (delivery time, seq), so the due messages are a prefix. With no
    // reordering the new entry goes at the back, found in O(log pending).
    Entry entry{seq, send_time_s, d.delivery_time_s, message};
    const auto at = std::upper_bound(pending_.begin(), pending_.end(), entry, earlier);
    pending_.insert(at, std::move(entry));
  }

  /// Delivers everything due by now_s (delivery_time_s <= now_s + 1e-9, the tolerance absorbing
  /// step arithmetic) and returns the newest message delivered so far, or nullptr if none. Due
  /// messages are taken in delivery order, so stale_skipped does not depend on how often this
  /// is called. The pointer is valid until the next call to push() or newest_at().
  const Entry* newest_at(double now_s) {
    while (!pending_.empty() && pending_.front().delivery_time_s <= now_s + 1e-9) {
      Entry& e = pending_.front();
      ++counters_.delivered;
      if (e.delivery_time_s > e.send_time_s + 1e-9) ++counters_.delayed;
      if (!newest_ || e.seq > newest_->seq) {
        newest_ = std::move(e);
      } else {
        ++counters_.stale_skipped;
      }
      pending_.pop_front();
    }
    return newest_ ? &*newest_ : nullptr;
  }

  const LinkCounters& counters() const { return counters_; }
  /// Messages accepted by the link whose delivery time has not come yet.
  std::size_t pending() const { return pending_.size(); }

 private:
  static bool earlier(const Entry& a, const Entry& b) {
    if (a.delivery_time_s != b.delivery_time_s) return a.delivery_time_s < b.delivery_time_s;
    return a.seq < b.seq;
  }

  std::deque<Entry> pending_;  // sorted by (delivery_time_s, seq)
  std::optional<Entry> newest_;
  LinkCounters counters_;
};

}  // namespace formation

#pragma once
/// One process's inbox for one topic (STYLE 6): the reader's listener stores a sample here,
/// under the owner's mutex, and the process loop takes it out. One template for every topic
/// and both time modes:
///  - lockstep: samples by step; taking step k marks every step <= k as used, and a later
///    copy of a used step (a re-send) is ignored without being counted;
///  - realtime: samples queued with a release time (a link model may hold them back), then
///    the newest released one, and (a Released::kKept box only) the list of released ones
///    since the last take.

#include <deque>
#include <map>
#include <utility>
#include <vector>

namespace formation::dds {

/// Whether a realtime mailbox keeps the list of released samples for take_released() (a
/// reader that uses only latest() must not: the list would grow by every sample of the run).
enum class Released { kLatestOnly, kKept };

template <class Msg>
class Mailbox {
 public:
  explicit Mailbox(Released released = Released::kLatestOnly) : keep_released_(released) {}

  // --- lockstep ---------------------------------------------------------------------------
  /// Stores the sample of its step. False for a re-send of a step already taken.
  bool put(const Msg& m) {
    if (m.step() <= taken_through_) return false;
    ++received_;
    by_step_[m.step()] = m;
    return true;
  }
  bool has(long long k) const { return by_step_.count(k) != 0; }
  /// The sample of step k (which must be there); steps <= k count as used from now on.
  Msg take(long long k) {
    auto it = by_step_.find(k);
    Msg m = it->second;
    by_step_.erase(by_step_.begin(), std::next(it));
    taken_through_ = k;
    return m;
  }

  // --- realtime ---------------------------------------------------------------------------
  /// Queues a sample that becomes visible at release_s (steady clock).
  void arrive(const Msg& m, double release_s) {
    ++received_;
    pending_.emplace_back(release_s, m);
  }
  /// Makes the samples whose release time has come visible: a sample newer than the newest
  /// becomes latest() and is appended to the released list. Calls on_release(release_s, m) for
  /// each such sample.
  template <class OnRelease>
  void release_due(double now_s, OnRelease on_release) {
    for (auto it = pending_.begin(); it != pending_.end();) {
      if (it->first > now_s) {
        ++it;
        continue;
      }
      if (it->second.step() > latest_step_) {
        latest_ = it->second;
        latest_step_ = it->second.step();
        latest_received_s_ = it->first;
        if (keep_released_ == Released::kKept) released_.emplace_back(it->first, it->second);
        on_release(it->first, it->second);
      }
      it = pending_.erase(it);
    }
  }
  void release_due(double now_s) {
    release_due(now_s, [](double, const Msg&) {});
  }
  bool has_latest() const { return latest_step_ >= 0; }
  const Msg& latest() const { return latest_; }
  long long latest_step() const { return latest_step_; }
  double latest_received_s() const { return latest_received_s_; }
  /// The samples released since the last call, in release order (with their release times).
  std::vector<std::pair<double, Msg>> take_released() {
    std::vector<std::pair<double, Msg>> out;
    out.swap(released_);
    return out;
  }
  std::size_t pending() const { return pending_.size(); }
  std::size_t released() const { return released_.size(); }

  // --- both -------------------------------------------------------------------------------
  /// Samples stored (lockstep re-sends of used steps excluded).
  long received() const { return received_; }
  /// Samples found invalid by the owner (non-finite fields): counted, never used.
  void count_invalid() { ++invalid_; }
  long invalid() const { return invalid_; }

 private:
  std::map<long long, Msg> by_step_;
  long long taken_through_ = -1;
  std::deque<std::pair<double, Msg>> pending_;
  Released keep_released_;
  std::vector<std::pair<double, Msg>> released_;
  Msg latest_{};
  long long latest_step_ = -1;
  double latest_received_s_ = -1.0;
  long received_ = 0;
  long invalid_ = 0;
};

}  // namespace formation::dds

#pragma once
/// The lockstep protocol's constants, defined once (docs/lockstep-protocol.md), and the
/// history a lockstep process keeps of its own outputs for re-sending.

#include <cstddef>
#include <deque>

namespace formation::process::lockstep {

/// The monitor reports its progress (the last step it recorded) every kProgressEvery steps.
inline constexpr long long kProgressEvery = 32;
/// The leader publishes step k only once the monitor has reported step k - kLeaderWindow: its
/// reference is a pure function of k and may run ahead, but the window bounds every queue.
inline constexpr long long kLeaderWindow = 64;
/// No process is more than kLeaderWindow + kProgressEvery steps ahead of the slowest reader of
/// its outputs (every agent needs the leader's step, and the leader waits for the monitor,
/// which needs every command). A process keeps that many of its last outputs for re-sending.
inline constexpr std::size_t kResendHistory = 128;
static_assert(kResendHistory >= static_cast<std::size_t>(kLeaderWindow + kProgressEvery),
              "the re-send history must cover the furthest a reader can lag behind a writer");
static_assert(kProgressEvery <= kLeaderWindow,
              "the leader would stall between two progress reports");
/// Off the per-step critical path, samples travel in batches of kBatchSteps consecutive steps
/// (the bound of the sequences in idl/formation.idl LeaderBatch and RecordBatch): the leader's
/// states to the agents and the monitor (the leader runs ahead), and each agent's record of its
/// steps to the monitor (the monitor may lag). Batch b covers steps b kBatchSteps ..
/// (b + 1) kBatchSteps - 1 (the last one ends at the last step).
inline constexpr long long kBatchSteps = 16;
/// The first step of the batch holding step k.
inline constexpr long long batch_start(long long k) { return k - k % kBatchSteps; }
/// True if step k ends its batch in a run whose last step is `last`.
inline constexpr bool batch_ends(long long k, long long last) {
  return (k + 1) % kBatchSteps == 0 || k == last;
}
/// The monitor, waiting for step m, has reported at least m - kProgressEvery; the agents' batch
/// of m ends at most kBatchSteps - 1 later, and the leader must be free to publish that far.
static_assert(kBatchSteps + kProgressEvery <= kLeaderWindow + 1,
              "a batch the monitor waits for would need leader states the window holds back");
/// Recovery of a sample the middleware lost (docs/lockstep-protocol.md "Recovery"):
///  - a process whose inputs for a step are kRequestAfterS late (longer in a slow run, below)
///    asks their writers for exactly those samples (a request on formation/resend/<writer>),
///    and again as often;
///    a writer answers from its history;
///  - every kResendAfterS / kRequestAfterS requests it re-sends its whole history (after 1 s
///    of waiting at the shortest delay; the fallback, for a lost request or a sample nobody
///    knows is missing).
/// Fast DDS reliability repairs a dropped datagram within one heartbeat period; what the
/// requests recover is a sample reliability considers delivered but the reader never saw.
inline constexpr double kRequestAfterS = 0.05;
/// ... or, when steps are slow (a large run), kRequestAfterWaits times the mean time this
/// process waits for a step's inputs, at most kRequestAfterMaxS: an input that arrives in a
/// normal step's time is not lost, and asking for it only loads the machine further.
inline constexpr double kRequestAfterWaits = 4.0;
inline constexpr double kRequestAfterMaxS = 0.25;
static_assert(kRequestAfterMaxS >= kRequestAfterS, "the adaptive delay only lengthens it");
inline constexpr double kResendAfterS = 1.0;
inline constexpr double kHeartbeatPeriodS = 0.1;
/// The reliable writers' heartbeat period of a run of `robots`: kHeartbeatPeriodS up to
/// kHeartbeatRobots robots, then growing with N to kHeartbeatRobots x kHeartbeatPeriodS at ten
/// times that. Heartbeats and their acknowledgements grow with writers x readers / period: at
/// N = 50 with 100 ms they outnumbered the data samples and halved the steps/s (26 against
/// 41-50 with 0.5-1 s, docs/performance.md). Recovery does not wait for them (the requests).
inline constexpr int kHeartbeatRobots = 10;
inline double heartbeat_period_s(int robots) {
  const double scale = static_cast<double>(robots) / kHeartbeatRobots;
  return kHeartbeatPeriodS * (scale < 1.0 ? 1.0 : scale > 10.0 ? 10.0 : scale);
}
static_assert(kResendAfterS >= 10 * kRequestAfterS,
              "the blanket re-send is the fallback, not the rule");

/// Batches kept for re-sending: as many steps as kResendHistory, and one batch more than the
/// furthest lag.
inline constexpr std::size_t kResendBatches = kResendHistory / kBatchSteps;
static_assert(kResendBatches * kBatchSteps >=
                  static_cast<std::size_t>(kLeaderWindow + kProgressEvery + kBatchSteps),
              "the batch history must cover the furthest a reader can lag behind a writer");

/// The last `capacity` outputs of one topic (samples or batches), oldest first.
template <class Msg>
class History {
 public:
  explicit History(std::size_t capacity = kResendHistory) : capacity_(capacity) {}
  void add(const Msg& m) {
    items_.push_back(m);
    if (items_.size() > capacity_) items_.pop_front();
  }
  /// Writes every kept sample for which keep(m) holds; returns how many were written.
  template <class Writer, class Keep>
  long resend(Writer& writer, Keep keep) {
    long n = 0;
    for (Msg& m : items_) {
      if (keep(m) && writer.write(m)) ++n;
    }
    return n;
  }
  template <class Writer>
  long resend(Writer& writer) {
    return resend(writer, [](const Msg&) { return true; });
  }
  std::size_t size() const { return items_.size(); }
  /// The kept sample of step k (a batch: whose first step is k), or null.
  Msg* find(long long k) {
    for (Msg& m : items_) {
      if (static_cast<long long>(m.step()) == k) return &m;
    }
    return nullptr;
  }

 private:
  std::size_t capacity_;
  std::deque<Msg> items_;
};

}  // namespace formation::process::lockstep

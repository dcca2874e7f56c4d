#pragma once
/// Link fault models (DESIGN.md "Faults"): delay with jitter, Bernoulli and Gilbert-Elliott
/// loss, outage windows, reordering on/off. Shared by `formation sim` and every DDS receive
/// path, so both make the same decisions: every random draw is a pure function of
/// (seed, link id, sequence number) through core/random.hpp.

#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace formation {

struct DelayModel {
  enum class Kind { kNone, kConstant, kUniform, kNormal, kExponential };
  Kind kind = Kind::kNone;
  double delay_s = 0.0;   // constant delay; base of uniform; mean of normal; shift of exponential
  double jitter_s = 0.0;  // uniform: width (delay in [delay_s, delay_s + jitter_s]);
                          // normal: standard deviation (truncated at 0);
                          // exponential: mean of the exponential part above the shift
};

struct LossModel {
  enum class Kind { kNone, kBernoulli, kGilbertElliott };
  Kind kind = Kind::kNone;
  double p = 0.0;          // Bernoulli loss probability
  double p_fail = 0.0;     // Gilbert-Elliott: P(good -> bad) per message
  double p_recover = 0.0;  // P(bad -> good) per message
  double loss_good = 0.0;  // loss probability in the good state
  double loss_bad = 1.0;   // loss probability in the bad state
};

struct TimeWindow {
  double start_s = 0.0;
  double end_s = 0.0;  // the link is down for start_s <= t < end_s
};

struct LinkConfig {
  DelayModel delay;
  LossModel loss;
  bool reorder = true;              // false: a message is never delivered before an earlier one
  std::vector<TimeWindow> outages;  // down windows (send time)
  bool is_perfect() const {
    return delay.kind == DelayModel::Kind::kNone && loss.kind == LossModel::Kind::kNone &&
           outages.empty();
  }
};

/// Throws std::invalid_argument naming the field and its value unless every probability is in
/// [0, 1], delay_s and jitter_s are finite and >= 0, and every outage has start_s <= end_s
/// (start_s finite; end_s may be +inf for "down for good").
void validate_link_config(const LinkConfig& config);

/// Stable 64-bit link ids (the random stream of a link).
enum class LinkKind : std::uint64_t {
  kNeighbour = 1,
  kLeader = 2,
  kPlantToAgent = 3,
  kAgentToPlant = 4
};

/// Id of the directed link from -> to: mix64(kind << 48 | (from + 1) << 24 | (to + 1)). The +1
/// offset lets -1 stand for the leader; the three fields do not overlap and mix64 is a bijection,
/// so distinct (kind, from, to) give distinct ids, the same on every platform and in every
/// process. Throws std::invalid_argument unless -1 <= from, to < 2^24 - 1.
std::uint64_t link_id(LinkKind kind, int from, int to);

struct LinkDecision {
  bool delivered = true;
  double delay_s = 0.0;          // effective delay delivery_time_s - send time, >= 0; 0 when lost
  double delivery_time_s = 0.0;  // send time + delay (after the no-reordering clamp)
  bool lost_to_outage = false;   // sent inside an outage window (takes precedence over loss)
  bool lost_to_loss = false;     // dropped by the loss model
};

/// One directed link. decide() must be called once per message, in increasing sequence order
/// (the Gilbert-Elliott state is a Markov chain over the messages); everything else is a pure
/// function of (seed, link, seq).
class LinkModel {
 public:
  LinkModel() = default;  // a perfect link
  /// Throws std::invalid_argument if the config is invalid (see validate_link_config).
  LinkModel(LinkConfig config, std::uint64_t seed, std::uint64_t link);

  /// Fate of message `seq` sent at send_time_s [s], in this order:
  /// 1. outage: lost if send_time_s lies in any [start_s, end_s);
  /// 2. loss: Bernoulli (lost if u < p) or Gilbert-Elliott (the state first moves good -> bad
  ///    with p_fail or bad -> good with p_recover, starting good; then lost with loss_good or
  ///    loss_bad). The chain moves once per call, outage or not, so an outage window does not
  ///    change which later messages the loss model drops;
  /// 3. delay: none 0; constant delay_s; uniform delay_s + jitter_s u; normal
  ///    max(0, delay_s + jitter_s n); exponential delay_s - jitter_s ln(1 - u);
  /// 4. without reordering, delivery is clamped to no earlier than the latest delivery so far.
  /// The loss, transition and delay draws use separate streams of (seed, link) indexed by seq.
  LinkDecision decide(std::uint64_t seq, double send_time_s);
  const LinkConfig& config() const { return config_; }
  /// Replaces the configuration from now on (live faults); keeps the Gilbert-Elliott state
  /// and the reordering clamp. Throws std::invalid_argument if the config is invalid.
  void reconfigure(const LinkConfig& config);

 private:
  LinkConfig config_;
  std::uint64_t seed_ = 0;
  std::uint64_t link_ = 0;
  bool bad_state_ = false;
  double last_delivery_s_ = -std::numeric_limits<double>::infinity();  // over all deliveries
};

/// Lockstep form of a delay: whole steps, floor(delay / dt + 0.5 + 1e-9) (round half up; the
/// 1e-9 keeps an exact half step such as 0.005 / 0.01 from rounding down). Never negative: 0 for
/// a NaN or non-positive result or a dt_s that is not > 0; saturates at the largest long.
long delay_steps(double delay_s, double dt_s);

}  // namespace formation

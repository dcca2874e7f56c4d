#pragma once
/// Link fault models (DESIGN.md "Faults"): delay with jitter, Bernoulli and Gilbert-Elliott
/// loss, outage windows, reordering on/off. Shared by `formation sim` and every DDS receive
/// path, so both make the same decisions: every random draw is a pure function of
/// (seed, link id, sequence number) through core/random.hpp.

#include <cstdint>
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

/// Stable 64-bit link ids (the random stream of a link).
enum class LinkKind : std::uint64_t { kNeighbour = 1, kLeader = 2, kPlantToAgent = 3, kAgentToPlant = 4 };
std::uint64_t link_id(LinkKind kind, int from, int to);

struct LinkDecision {
  bool delivered = true;
  double delay_s = 0.0;        // >= 0; meaningful when delivered
  double delivery_time_s = 0.0;  // send time + delay (after the no-reordering clamp)
  bool lost_to_outage = false;
  bool lost_to_loss = false;
};

/// One directed link. decide() must be called once per message, in increasing sequence order
/// (the Gilbert-Elliott state is a Markov chain over the messages); everything else is a pure
/// function of (seed, link, seq).
class LinkModel {
 public:
  LinkModel() = default;  // a perfect link
  LinkModel(LinkConfig config, std::uint64_t seed, std::uint64_t link);

  LinkDecision decide(std::uint64_t seq, double send_time_s);
  const LinkConfig& config() const { return config_; }
  /// Replaces the configuration from now on (live faults); keeps the Gilbert-Elliott state
  /// and the reordering clamp.
  void reconfigure(const LinkConfig& config) { config_ = config; }

 private:
  LinkConfig config_;
  std::uint64_t seed_ = 0;
  std::uint64_t link_ = 0;
  bool bad_state_ = false;
  double last_delivery_s_ = -1e300;
};

/// Lockstep form of a delay: whole steps, round(delay / dt) (round half up).
long delay_steps(double delay_s, double dt_s);

}  // namespace formation

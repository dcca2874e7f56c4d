#include "core/network/link_model.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include "core/random.hpp"

namespace formation {
namespace {

// Per-purpose salts: each kind of draw gets its own stream, so e.g. switching the delay model
// never changes which messages are lost.
constexpr std::uint64_t kSaltLoss = 0x6c6f73732d647261ULL;         // "loss-dra"
constexpr std::uint64_t kSaltTransition = 0x67652d7472616e73ULL;   // "ge-trans"
constexpr std::uint64_t kSaltDelay = 0x64656c61792d7531ULL;        // "delay-u1"
constexpr std::uint64_t kSaltDelayNormal = 0x64656c61792d6e31ULL;  // "delay-n1"

constexpr int kMaxNodeId = (1 << 24) - 2;  // from + 1 and to + 1 must fit in 24 bits

std::string format_value(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.9g", value);
  return buffer;
}

[[noreturn]] void reject(const std::string& field, double value, const char* requirement) {
  throw std::invalid_argument("LinkConfig: " + field + " = " + format_value(value) + " " +
                              requirement);
}

void require_probability(const char* field, double value) {
  // Written so that NaN fails too.
  if (!(value >= 0.0 && value <= 1.0)) reject(field, value, "must be in [0, 1]");
}

void require_non_negative(const char* field, double value) {
  if (!(std::isfinite(value) && value >= 0.0)) reject(field, value, "must be finite and >= 0");
}

}  // namespace

void validate_link_config(const LinkConfig& config) {
  require_non_negative("delay.delay_s", config.delay.delay_s);
  require_non_negative("delay.jitter_s", config.delay.jitter_s);
  require_probability("loss.p", config.loss.p);
  require_probability("loss.p_fail", config.loss.p_fail);
  require_probability("loss.p_recover", config.loss.p_recover);
  require_probability("loss.loss_good", config.loss.loss_good);
  require_probability("loss.loss_bad", config.loss.loss_bad);
  for (std::size_t i = 0; i < config.outages.size(); ++i) {
    const TimeWindow& w = config.outages[i];
    const std::string prefix = "outages[" + std::to_string(i) + "]";
    if (!std::isfinite(w.start_s)) reject(prefix + ".start_s", w.start_s, "must be finite");
    if (!(w.end_s >= w.start_s)) {
      reject(prefix + ".end_s", w.end_s,
             ("must be >= start_s = " + format_value(w.start_s)).c_str());
    }
  }
}

std::uint64_t link_id(LinkKind kind, int from, int to) {
  for (const int node : {from, to}) {
    if (node < -1 || node > kMaxNodeId) {
      throw std::invalid_argument("link_id: node id " + std::to_string(node) + " outside [-1, " +
                                  std::to_string(kMaxNodeId) + "]");
    }
  }
  const auto from_bits = static_cast<std::uint64_t>(from + 1);
  const auto to_bits = static_cast<std::uint64_t>(to + 1);
  return mix64((static_cast<std::uint64_t>(kind) << 48) | (from_bits << 24) | to_bits);
}

LinkModel::LinkModel(LinkConfig config, std::uint64_t seed, std::uint64_t link)
    : config_(std::move(config)), seed_(seed), link_(link) {
  validate_link_config(config_);
}

void LinkModel::reconfigure(const LinkConfig& config) {
  validate_link_config(config);
  config_ = config;
}

LinkDecision LinkModel::decide(std::uint64_t seq, double send_time_s) {
  LinkDecision d;
  d.delivery_time_s = send_time_s;

  const LossModel& loss = config_.loss;
  bool lost = false;
  switch (loss.kind) {
    case LossModel::Kind::kNone:
      break;
    case LossModel::Kind::kBernoulli:
      lost = random_uniform(seed_, mix64(link_ ^ kSaltLoss), seq) < loss.p;
      break;
    case LossModel::Kind::kGilbertElliott: {
      const double u_transition = random_uniform(seed_, mix64(link_ ^ kSaltTransition), seq);
      bad_state_ = bad_state_ ? !(u_transition < loss.p_recover) : u_transition < loss.p_fail;
      const double p_loss = bad_state_ ? loss.loss_bad : loss.loss_good;
      lost = random_uniform(seed_, mix64(link_ ^ kSaltLoss), seq) < p_loss;
      break;
    }
  }

  for (const TimeWindow& w : config_.outages) {
    if (send_time_s >= w.start_s && send_time_s < w.end_s) {
      d.delivered = false;
      d.lost_to_outage = true;
      return d;
    }
  }
  if (lost) {
    d.delivered = false;
    d.lost_to_loss = true;
    return d;
  }

  const DelayModel& delay = config_.delay;
  double delay_s = 0.0;
  switch (delay.kind) {
    case DelayModel::Kind::kNone:
      break;
    case DelayModel::Kind::kConstant:
      delay_s = delay.delay_s;
      break;
    case DelayModel::Kind::kUniform:
      delay_s =
          delay.delay_s + delay.jitter_s * random_uniform(seed_, mix64(link_ ^ kSaltDelay), seq);
      break;
    case DelayModel::Kind::kNormal:
      delay_s = std::max(
          0.0, delay.delay_s +
                   delay.jitter_s * random_normal(seed_, mix64(link_ ^ kSaltDelayNormal), seq));
      break;
    case DelayModel::Kind::kExponential:
      // u in [0, 1), so log1p(-u) is finite.
      delay_s = delay.delay_s -
                delay.jitter_s * std::log1p(-random_uniform(seed_, mix64(link_ ^ kSaltDelay), seq));
      break;
  }

  double delivery_s = send_time_s + delay_s;
  if (!config_.reorder && delivery_s < last_delivery_s_) {
    delivery_s = last_delivery_s_;
    delay_s = delivery_s - send_time_s;
  }
  // Tracked with reordering on too, so switching it off live cannot let a message overtake one
  // already scheduled. The comparison ignores a NaN send time rather than poisoning the clamp.
  if (delivery_s > last_delivery_s_) last_delivery_s_ = delivery_s;
  d.delay_s = delay_s;
  d.delivery_time_s = delivery_s;
  return d;
}

long delay_steps(double delay_s, double dt_s) {
  if (!(dt_s > 0.0)) return 0;
  const double steps = std::floor(delay_s / dt_s + 0.5 + 1e-9);
  if (!(steps > 0.0)) return 0;
  constexpr long kMax = std::numeric_limits<long>::max();
  if (steps >= static_cast<double>(kMax)) return kMax;
  return static_cast<long>(steps);
}

}  // namespace formation

#pragma once
/// What one agent and one plant do per step, including what their links deliver. The
/// in-process simulator and the lockstep DDS processes both run exactly this code with the
/// same link seeds, so they make the same drop/delay decisions (DESIGN.md "Faults").
///
/// Lockstep link semantics: the message of step k is offered to its link at t_k; a delay is
/// rounded to whole steps (round(delay / dt)); at step k the receiver uses the newest message
/// (highest step) delivered by then. Before a link has delivered anything the receiver uses the
/// step-0 message: robots stood still at their initial states before t = 0, so the delayed
/// past is the initial state (the constant initial function of delay-differential theory).

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/control/agent.hpp"
#include "core/model/plant.hpp"
#include "core/model/sensor.hpp"
#include "core/network/link_model.hpp"

namespace formation {

/// A change of link configurations: given a link (kind "leader" | "plant" | "neighbour" |
/// "command", sending robot, receiving robot; the leader sends as -1) and its configuration,
/// the new configuration, or nothing to leave it.
using LinkChange = std::function<std::optional<LinkConfig>(const std::string& kind, int from,
                                                           int to, const LinkConfig& current)>;

/// A lost (or not yet delivered) neighbour message: use the last one delivered, or leave the
/// neighbour's term out of the consensus sum for this step.
enum class LossPolicy { kHold, kDrop };

struct NetworkOptions {
  std::uint64_t seed = 1;
  double dt_s = 0.01;
  /// true: the agent pairs each neighbour's delayed state with its own state of the same step
  /// (x_j(t - tau) - x_i(t - tau), the classic symmetric-delay consensus model); false: with
  /// its current state (x_j(t - tau) - x_i(t), pure transmission delay).
  bool symmetric_delay = false;
  LossPolicy on_loss = LossPolicy::kHold;
  /// One random stream per undirected edge (both directions decide alike).
  bool symmetric_links = false;
};

/// Age of information in steps, as a histogram capped at kBins - 1 steps (the last bin holds
/// every older age). The bins grow to the largest age recorded, never past kBins: a perfect
/// link, whose every age is 0, holds no bins at all.
class AgeHistogram {
 public:
  static constexpr std::size_t kBins = 4096;

  void record(long age) {
    const auto bin = static_cast<std::size_t>(std::clamp<long>(age, 0, kBins - 1));
    if (bin >= bins_.size() && bin > 0) {
      const bool all_zero = bins_.empty();
      // Doubling, but never past kBins: the bins stay bounded at kBins counts.
      if (bin >= bins_.capacity()) {
        bins_.reserve(std::min(kBins, std::max(bin + 1, 2 * bins_.capacity())));
      }
      bins_.resize(bin + 1, 0);
      if (all_zero) bins_[0] = static_cast<std::uint64_t>(count_);
    }
    if (!bins_.empty()) ++bins_[bin];
    sum_ += age;
    ++count_;
  }
  /// Nearest rank over the recorded ages, p in [0, 100]; 0 before any.
  long percentile(double p) const {
    const auto total = static_cast<std::uint64_t>(count_);
    if (total == 0) return 0;
    const auto rank = static_cast<std::uint64_t>(std::ceil(p / 100.0 * static_cast<double>(total)));
    const std::uint64_t wanted = std::max<std::uint64_t>(rank, 1);
    if (bins_.empty()) return wanted <= total ? 0 : static_cast<long>(kBins - 1);
    std::uint64_t seen = 0;
    for (std::size_t a = 0; a < bins_.size(); ++a) {
      seen += bins_[a];
      if (seen >= wanted) return static_cast<long>(a);
    }
    return static_cast<long>(kBins - 1);
  }
  double mean() const { return count_ ? static_cast<double>(sum_) / count_ : 0.0; }
  /// Heap bytes of the bins (at most kBins * 8).
  std::size_t heap_bytes() const { return bins_.capacity() * sizeof(std::uint64_t); }

 private:
  std::vector<std::uint64_t> bins_;  // bins_[a]: how many ages a; empty while every age was 0
  long long sum_ = 0;
  long long count_ = 0;
};

/// One directed link's receive side in steps. A perfect link owns no heap memory: nothing is
/// ever pending and its age histogram stays empty (memory_bytes()).
template <class T>
class StepLink {
 public:
  StepLink() = default;
  /// use_initial: before any delivery, newest_at() returns the step-0 message (false: null).
  StepLink(LinkModel model, double dt_s, bool use_initial = true)
      : model_(std::move(model)), dt_(dt_s), use_initial_(use_initial) {}

  /// Offers the message of step k. Returns false if the link loses it.
  bool offer(long k, const T& message) {
    ++counters_.sent;
    if (k == 0 && use_initial_ && !delivered_any_) newest_ = Item{0, message};
    if (pending_.empty() && model_.config().is_perfect()) {
      // Fast path, same outcome as below: a perfect link delivers at the send step (nothing
      // is pending, so no earlier message can arrive after it).
      ++counters_.delivered;
      if (take_if_newer(Item{k, message})) fresh_ = true;
      return true;
    }
    const LinkDecision d =
        model_.decide(static_cast<std::uint64_t>(k), static_cast<double>(k) * dt_);
    if (!d.delivered) {
      ++counters_.dropped;
      return false;
    }
    const long steps = delay_steps(d.delivery_time_s - static_cast<double>(k) * dt_, dt_);
    pending_.push_back({k + steps, Item{k, message}});
    return true;
  }

  /// Delivers what is due at step k; returns whether a message newer than the previous
  /// newest arrived, and the newest (or the step-0 message before any delivery).
  const T* newest_at(long k, bool* fresh = nullptr) {
    bool got = fresh_;
    fresh_ = false;
    // Delivers in offer order and keeps the rest in order, in one pass.
    std::size_t kept = 0;
    for (std::size_t i = 0; i < pending_.size(); ++i) {
      auto& [due, item] = pending_[i];
      if (due <= k) {
        ++counters_.delivered;
        if (due > item.step) ++counters_.delayed;
        if (take_if_newer(item)) got = true;
      } else {
        if (kept != i) pending_[kept] = std::move(pending_[i]);
        ++kept;
      }
    }
    pending_.erase(pending_.begin() + static_cast<std::ptrdiff_t>(kept), pending_.end());
    if (fresh != nullptr) *fresh = got;
    if (!newest_) return nullptr;
    record_age(k - newest_->step);  // the step-0 message before any delivery: age k
    return &newest_->message;
  }
  long newest_step() const { return newest_ ? newest_->step : 0; }
  long last_age_steps() const { return last_age_steps_; }
  LinkModel& model() { return model_; }

  struct Counters {
    std::uint64_t sent = 0;
    std::uint64_t delivered = 0;
    std::uint64_t dropped = 0;
    std::uint64_t delayed = 0;
  };
  const Counters& counters() const { return counters_; }
  /// Age of information of the message used at each step, in steps: percentile p in [0, 100]
  /// (nearest rank over a histogram capped at AgeHistogram::kBins - 1 steps) and mean.
  long age_percentile_steps(double p) const { return ages_.percentile(p); }
  double age_mean_steps() const { return ages_.mean(); }
  /// Bytes this link owns: the object, the messages in flight (capacity), the age bins and
  /// the outage windows of its configuration.
  std::size_t memory_bytes() const {
    return sizeof(*this) + pending_.capacity() * sizeof(Pending) + ages_.heap_bytes() +
           model_.config().outages.capacity() * sizeof(TimeWindow);
  }
  /// Bytes of one message in flight (held until its delivery step).
  static constexpr std::size_t in_flight_bytes() { return sizeof(Pending); }

 private:
  struct Item {
    long step;
    T message;
  };
  using Pending = std::pair<long, Item>;  // (delivery step, message)
  /// Makes item the newest if it is newer than the newest delivered (or nothing was
  /// delivered yet); returns whether it did.
  bool take_if_newer(const Item& item) {
    if (delivered_any_ && item.step <= newest_->step) return false;
    newest_ = item;
    delivered_any_ = true;
    return true;
  }
  void record_age(long age) {
    last_age_steps_ = age;
    ages_.record(age);
  }

  LinkModel model_;
  double dt_ = 0.01;
  std::vector<Pending> pending_;  // in offer order
  /// The newest delivered message, or before any delivery the step-0 message (use_initial).
  std::optional<Item> newest_;
  long last_age_steps_ = 0;
  AgeHistogram ages_;
  Counters counters_;
  bool use_initial_ = true;
  bool delivered_any_ = false;
  bool fresh_ = false;  // the fast path delivered a newer message since the last newest_at()
};

struct PlantSample {
  PlantState x;
  PlantOutput output;
};

struct CommandSample {
  Vec2 command = Vec2::Zero();
  PlantInput input;
  bool halted = false;
};

/// The links into agent i and its per-step computation.
class AgentRuntime {
 public:
  struct Links {
    LinkConfig leader;                   // leader -> agent i
    LinkConfig plant;                    // plant i -> agent i
    std::vector<LinkConfig> neighbours;  // agent j -> agent i, per in-neighbour
  };

  /// input_dim: the plant's input size (for the zero command of a halted step). The link
  /// configurations move into the links (pass an rvalue to keep one copy per link).
  AgentRuntime(int id, std::unique_ptr<AgentController> agent, std::vector<int> in_neighbours,
               std::vector<double> weights, Links links, const NetworkOptions& options,
               int input_dim);

  /// The robot's sensors: from now on share() offers the plant link what they measure of the
  /// true sample instead of the sample itself (null: ideal sensors).
  void set_sensor(std::unique_ptr<const SensorModel> sensor) { sensor_ = std::move(sensor); }

  /// Step k, part 1: offers the leader and the (measured) plant messages of step k to their
  /// links and returns the consensus state this agent shares at step k (from what was
  /// delivered).
  const AgentShared& share(long k, const LeaderState& leader, const PlantSample& plant);

  /// Step k, part 2: offers the in-neighbours' shares of step k (in in_neighbours order) and
  /// computes the command from what was delivered.
  CommandSample compute(long k, std::span<const AgentShared> neighbour_shares);

  /// The plant sample the step used (delivered newest) and its desired state.
  const PlantSample& used_plant() const { return *used_plant_; }
  const AgentShared& shared() const { return shared_; }
  const AgentController& agent() const { return *agent_; }
  AgentController& agent() { return *agent_; }  // e.g. to give it a state (set_state_values)
  const std::vector<int>& in_neighbours() const { return neighbours_; }
  /// Non-finite samples (plant states, neighbour states) that were delivered but not used.
  long invalid_samples() const { return invalid_; }
  const StepLink<AgentShared>& neighbour_link(std::size_t k) const { return neighbour_links_[k]; }
  LinkConfig neighbour_config(std::size_t k) { return neighbour_links_[k].model().config(); }
  void reconfigure_neighbour(std::size_t k, const LinkConfig& c) {
    neighbour_links_[k].model().reconfigure(c);
  }
  /// Applies a change to every link into this agent; returns how many links changed.
  int reconfigure(const LinkChange& change);
  /// Bytes this runtime owns for its links (StepLink::memory_bytes of each, the neighbour
  /// lists and the per-step scratch); the controller is not counted.
  std::size_t link_memory_bytes() const;

 private:
  int id_;
  std::unique_ptr<AgentController> agent_;
  std::unique_ptr<const SensorModel> sensor_;  // null: ideal sensors
  std::vector<int> neighbours_;
  std::vector<double> weights_;
  NetworkOptions options_;
  StepLink<LeaderState> leader_link_;
  StepLink<PlantSample> plant_link_;
  std::vector<StepLink<AgentShared>> neighbour_links_;
  const PlantSample* used_plant_ = nullptr;
  int input_dim_ = 2;
  bool halted_ = false;
  long invalid_ = 0;
  double t_ = 0.0;
  AgentShared shared_;
  std::deque<std::pair<long, Vec2>> own_errors_;  // (step, e_i) for the symmetric model
  std::vector<NeighbourTerm> terms_;
};

/// The link into plant i: the plant applies the newest delivered command (zero before any).
class PlantRuntime {
 public:
  PlantRuntime(LinkConfig command_link, int id, const NetworkOptions& options, int input_dim);
  /// The actuators' limits (empty: none): input_for() saturates the delivered input.
  void set_input_max(const PlantInput& max) { input_max_ = max; }
  /// Offers command k and returns the input to hold over [t_k, t_k + dt], saturated.
  const PlantInput& input_for(long k, const CommandSample& command);
  const StepLink<CommandSample>& link() const { return link_; }
  int reconfigure(const LinkChange& change);

 private:
  int id_;
  StepLink<CommandSample> link_;
  PlantInput zero_;
  PlantInput input_max_;
  PlantInput applied_;
};

}  // namespace formation

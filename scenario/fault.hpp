#pragma once
/// Link fault commands: scheduled in a scenario (`faults:`) or injected live with
/// `formation fault`. A command selects links (a kind, and optionally the sending and receiving
/// robot) and changes their fault model from then on.

#include <optional>
#include <string>

#include "core/network/link_model.hpp"

namespace formation::scenario {

struct FaultCommand {
  std::string kind = "neighbour";  // neighbour | leader | plant | command | all
  long from = -1;                  // sending robot (neighbour links); -1: any
  long to = -1;                    // receiving robot; -1: any
  bool clear = false;              // back to a perfect link (then the changes below)
  std::optional<double> delay_s;   // constant delay (s)
  std::optional<double> jitter_s;  // uniform jitter width (s)
  std::optional<double> loss_p;    // Bernoulli loss probability
  std::optional<bool> down;        // true: link down until changed again

  /// Does it change anything (a clear, or one of the settings above)? One that does not is
  /// refused by its senders (formation fault, the live view).
  bool changes_anything() const {
    return clear || delay_s.has_value() || jitter_s.has_value() || loss_p.has_value() ||
           down.has_value();
  }
  /// Does the command select this link? kind is "neighbour", "leader", "plant" or "command".
  bool selects(const std::string& link_kind, long link_from, long link_to) const;
  /// The link's configuration after the command.
  LinkConfig apply(const LinkConfig& current) const;
  /// One-line JSON (the control message text); parse() reads it back. Throws
  /// std::invalid_argument on bad text or values.
  std::string to_text() const;
  static FaultCommand parse(const std::string& text);
  /// Human-readable, e.g. "link 1->2: loss 0.3, delay 0.05 s".
  std::string describe() const;
};

}  // namespace formation::scenario

#include "scenario/fault.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

namespace formation::scenario {

bool FaultCommand::selects(const std::string& link_kind, long link_from, long link_to) const {
  if (kind != "all" && kind != link_kind) return false;
  if (to >= 0 && to != link_to) return false;
  if (from >= 0 && link_kind == "neighbour" && from != link_from) return false;
  return true;
}

LinkConfig FaultCommand::apply(const LinkConfig& current) const {
  LinkConfig c = clear ? LinkConfig{} : current;
  if (delay_s || jitter_s) {
    const double d = delay_s ? *delay_s : c.delay.delay_s;
    const double j = jitter_s ? *jitter_s : (c.delay.kind == DelayModel::Kind::kUniform ? c.delay.jitter_s : 0.0);
    c.delay.delay_s = d;
    c.delay.jitter_s = j;
    c.delay.kind = j > 0.0 ? DelayModel::Kind::kUniform : (d > 0.0 ? DelayModel::Kind::kConstant : DelayModel::Kind::kNone);
  }
  if (loss_p) {
    c.loss = LossModel{};
    if (*loss_p > 0.0) {
      c.loss.kind = LossModel::Kind::kBernoulli;
      c.loss.p = *loss_p;
    }
  }
  if (down) {
    // Down: an outage from now on (t >= 0) that the next command may lift.
    c.outages.erase(std::remove_if(c.outages.begin(), c.outages.end(),
                                   [](const TimeWindow& w) { return std::isinf(w.end_s); }),
                    c.outages.end());
    if (*down) c.outages.push_back({0.0, std::numeric_limits<double>::infinity()});
  }
  validate_link_config(c);
  return c;
}

std::string FaultCommand::to_text() const {
  nlohmann::json j{{"kind", kind}, {"from", from}, {"to", to}, {"clear", clear}};
  if (delay_s) j["delay_s"] = *delay_s;
  if (jitter_s) j["jitter_s"] = *jitter_s;
  if (loss_p) j["loss_p"] = *loss_p;
  if (down) j["down"] = *down;
  return j.dump();
}

FaultCommand FaultCommand::parse(const std::string& text) {
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object()) throw std::invalid_argument("fault command is not a JSON object: " + text);
  FaultCommand f;
  try {
    f.kind = j.value("kind", "neighbour");
    f.from = j.value("from", -1L);
    f.to = j.value("to", -1L);
    f.clear = j.value("clear", false);
    if (j.contains("delay_s")) f.delay_s = j["delay_s"].get<double>();
    if (j.contains("jitter_s")) f.jitter_s = j["jitter_s"].get<double>();
    if (j.contains("loss_p")) f.loss_p = j["loss_p"].get<double>();
    if (j.contains("down")) f.down = j["down"].get<bool>();
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument(std::string("fault command: ") + e.what());
  }
  if (f.kind != "neighbour" && f.kind != "leader" && f.kind != "plant" && f.kind != "command" && f.kind != "all") {
    throw std::invalid_argument("fault command: unknown link kind '" + f.kind + "'");
  }
  if (f.delay_s && !(*f.delay_s >= 0.0)) throw std::invalid_argument("fault command: delay_s must be >= 0");
  if (f.jitter_s && !(*f.jitter_s >= 0.0)) throw std::invalid_argument("fault command: jitter_s must be >= 0");
  if (f.loss_p && !(*f.loss_p >= 0.0 && *f.loss_p <= 1.0)) {
    throw std::invalid_argument("fault command: loss_p must be in [0, 1]");
  }
  return f;
}

std::string FaultCommand::describe() const {
  std::ostringstream os;
  os << kind << " link";
  if (kind == "neighbour" || kind == "all") {
    os << " " << (from >= 0 ? std::to_string(from) : "*") << "->" << (to >= 0 ? std::to_string(to) : "*");
  } else {
    os << " of robot " << (to >= 0 ? std::to_string(to) : "*");
  }
  os << ":";
  if (clear) os << " clear";
  if (delay_s) os << " delay " << *delay_s << " s";
  if (jitter_s) os << " jitter " << *jitter_s << " s";
  if (loss_p) os << " loss " << *loss_p;
  if (down) os << (*down ? " down" : " up");
  return os.str();
}

}  // namespace formation::scenario

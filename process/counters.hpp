#pragma once
/// The counters every process reports during a run (once per second, on formation/status) and
/// at its end (its stats file). The monitor's progress line and summary.json both sum the same
/// reports, so what a user sees during a run is what the summary says at the end, also for a
/// process that died (its last report counts).

#include <nlohmann/json.hpp>
#include <string>

namespace formation::process {

struct Counters {
  long ticks = 0;            // realtime: loop ticks run
  long deadline_misses = 0;  // realtime: ticks that ran or finished late
  long halted_steps = 0;     // steps with a zero input (stale, missing or invalid data)
  long link_dropped = 0;     // realtime: samples the link fault model dropped on receipt
  long resends = 0;          // lockstep: times the process re-sent all its recent outputs
  long requests = 0;         // lockstep: resend requests it sent for missing inputs
  long served = 0;           // lockstep: samples it re-sent on request
  long invalid_samples = 0;  // non-finite samples received and never used

  Counters& operator+=(const Counters& o) {
    ticks += o.ticks;
    deadline_misses += o.deadline_misses;
    halted_steps += o.halted_steps;
    link_dropped += o.link_dropped;
    resends += o.resends;
    requests += o.requests;
    served += o.served;
    invalid_samples += o.invalid_samples;
    return *this;
  }
  nlohmann::json to_json() const {
    return {{"ticks", ticks},
            {"deadline_misses", deadline_misses},
            {"halted_steps", halted_steps},
            {"link_dropped", link_dropped},
            {"lockstep_resends", resends},
            {"resend_requests", requests},
            {"resent_on_request", served},
            {"invalid_samples", invalid_samples}};
  }
  static Counters from_json(const nlohmann::json& j) {
    Counters c;
    c.ticks = j.value("ticks", 0L);
    c.deadline_misses = j.value("deadline_misses", 0L);
    c.halted_steps = j.value("halted_steps", 0L);
    c.link_dropped = j.value("link_dropped", 0L);
    c.resends = j.value("lockstep_resends", 0L);
    c.requests = j.value("resend_requests", 0L);
    c.served = j.value("resent_on_request", 0L);
    c.invalid_samples = j.value("invalid_samples", 0L);
    return c;
  }
};

}  // namespace formation::process

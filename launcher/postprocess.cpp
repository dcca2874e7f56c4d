#include "launcher/postprocess.hpp"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <optional>
#include <sstream>
#include <vector>

#include "core/stats.hpp"
#include "io/controller_state.hpp"
#include "io/plant_state.hpp"
#include "io/run_dir.hpp"
#include "process/counters.hpp"

namespace formation::cli {

namespace fs = std::filesystem;

namespace {

nlohmann::json read_json(const fs::path& p) {
  std::ifstream in(p);
  if (!in) return nlohmann::json();
  nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  return j.is_discarded() ? nlohmann::json() : j;
}

/// (t, formation_rms) of every row of metrics.csv.
std::vector<std::pair<double, double>> formation_rms_series(const fs::path& dir) {
  std::vector<std::pair<double, double>> metrics;
  std::ifstream in(dir / "metrics.csv");
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string cell;
    std::vector<std::string> cells;
    while (std::getline(ss, cell, ',')) cells.push_back(cell);
    if (cells.size() >= 6) metrics.emplace_back(std::stod(cells[1]), std::stod(cells[5]));
  }
  return metrics;
}

/// process_events with, for every kill, how long the monitor took to see the robot's writers
/// lose liveliness, how long after its restart they were alive again (rejoined_after_s), and the
/// formation's recovery time: from the restart (or the kill, if never restarted) until
/// formation_rms is back within max(1.5 x its value at the kill, 2 cm) for good.
void add_process_events(nlohmann::json& summary, nlohmann::json events,
                        const nlohmann::json& liveliness,
                        const std::vector<std::pair<double, double>>& metrics) {
  auto rms_at = [&](double t) {
    double v = 0.0;
    for (const auto& [tt, e] : metrics) {
      if (tt > t) break;
      v = e;
    }
    return v;
  };
  std::optional<double> recovery;
  for (auto& ev : events) {
    const std::string action = ev["action"];
    if (action.rfind("killed", 0) != 0 && action != "died") continue;
    const double kill_steady = ev["steady_s"];
    for (const auto& l : liveliness) {
      if (l["event"] == "lost" && l["process"] == ev["process"] &&
          l["steady_s"].get<double>() >= kill_steady - 0.05) {
        ev["detected_after_s"] = std::max(0.0, l["steady_s"].get<double>() - kill_steady);
        break;
      }
    }
    const double t_kill = ev["t_s"];
    double t_from = t_kill;
    for (const auto& r : events) {
      if (r["action"] == "restarted" && r["process"] == ev["process"] &&
          r["t_s"].get<double>() > t_kill) {
        t_from = r["t_s"];
        break;
      }
    }
    // When the restarted process was back: the monitor saw its writers alive again. On a
    // loaded machine starting a process and matching its peers takes seconds of its own.
    for (const auto& r : events) {
      if (r["action"] != "restarted" || r["process"] != ev["process"] ||
          r["t_s"].get<double>() <= t_kill)
        continue;
      for (const auto& l : liveliness) {
        if (l["event"] == "alive" && l["process"] == ev["process"] &&
            l["steady_s"].get<double>() >= r["steady_s"].get<double>()) {
          ev["rejoined_after_s"] = l["steady_s"].get<double>() - r["steady_s"].get<double>();
          break;
        }
      }
      break;
    }
    const double band = std::max(1.5 * rms_at(t_kill), 0.02);
    bool back = false;  // within the band from back_t on, for good
    double back_t = 0.0;
    double peak = 0.0;
    for (const auto& [t, e] : metrics) {
      if (t >= t_kill) peak = std::max(peak, e);
      if (t < t_from) continue;
      if (e > band) {
        back = false;
      } else if (!back) {
        back = true;
        back_t = t;
      }
    }
    ev["recovery_time_s"] = back ? nlohmann::json(back_t - t_from) : nlohmann::json();
    if (back) recovery = std::max(recovery.value_or(0.0), back_t - t_from);
    ev["peak_formation_error_m"] = peak;
  }
  summary["process_events"] = events;
  summary["recovery_time_s"] = recovery ? nlohmann::json(*recovery) : nlohmann::json();
}

}  // namespace

bool finish_run_dir(const fs::path& dir, const RunOptions& o, const RunFacts& facts,
                    std::string* why) {
  nlohmann::json summary = read_json(dir / "summary.json");  // the monitor's metrics
  if (!summary.is_object() || summary.value("steps", -1L) < 0) {
    *why = "the run produced no results: the monitor wrote no summary.json";
    return false;
  }
  {
    std::ifstream states(dir / "states.csv");
    std::string header, row;
    if (!std::getline(states, header) || !std::getline(states, row)) {
      *why = "the run produced no results: states.csv has no row";
      return false;
    }
  }
  const nlohmann::json monitor = read_json(dir / "logs" / "monitor.stats.json");
  const nlohmann::json reported = monitor.is_object()
                                      ? monitor.value("reported", nlohmann::json::object())
                                      : nlohmann::json::object();

  // Counters: each process's stats file, or (it died) its last report as the monitor heard it.
  // The monitor's progress lines sum the same reports.
  process::Counters total;
  nlohmann::json per_process = nlohmann::json::object();
  std::vector<double> lat50, lat99, age50;
  long received = 0;
  std::vector<std::string> names = {"leader", "monitor"};
  for (int i = 0; i < facts.robots; ++i) {
    names.push_back("plant" + std::to_string(i));
    names.push_back("agent" + std::to_string(i));
  }
  for (const std::string& name : names) {
    const nlohmann::json j = read_json(dir / "logs" / (name + ".stats.json"));
    process::Counters c;
    if (j.is_object()) {
      c = process::Counters::from_json(j);
      if (j.value("latency_count", 0L) > 0) {
        lat50.push_back(j["latency_p50_s"]);
        lat99.push_back(j["latency_p99_s"]);
      }
      for (const auto& l : j.value("links", nlohmann::json::array())) {
        received += l.value("received", 0L);
        if (o.mode == "realtime") {
          age50.push_back(l.value("age_p50_s", 0.0));
        }
      }
    } else if (reported.contains(name)) {
      c = process::Counters::from_json(reported[name]);
    } else {
      continue;
    }
    per_process[name] = c.to_json();
    total += c;
  }
  summary["mode"] = o.mode;
  summary["transport"] = o.transport;
  if (o.mode == "lockstep") summary["delivery"] = o.delivery;
  summary["domain"] = facts.domain;
  summary["run_id"] = facts.run_id;
  summary["launch_to_matched_s"] = facts.matched_s;
  summary["halted_steps"] = total.halted_steps;
  summary["invalid_samples_dropped"] = total.invalid_samples;
  summary["link_dropped"] = total.link_dropped;
  summary["lockstep_resends"] = total.resends;
  summary["lockstep_resend_requests"] = total.requests;
  summary["lockstep_resent_on_request"] = total.served;
  summary["neighbour_samples_received"] = received;
  summary["process_counters"] = per_process;
  summary["teardown_aborts"] = facts.teardown_aborts;
  if (!facts.foreign_runs.empty()) summary["foreign_runs_seen"] = facts.foreign_runs;
  summary["clock"] = facts.clock;
  if (!facts.pss_kib.empty()) {
    long sum = 0;
    long max = 0;
    for (const auto& [name, kib] : facts.pss_kib) {
      sum += kib;
      max = std::max(max, kib);
    }
    summary["pss_kib_mean"] = static_cast<double>(sum) / static_cast<double>(facts.pss_kib.size());
    summary["pss_kib_max"] = max;
    summary["pss_kib_total"] = sum;
  }
  if (o.mode == "lockstep") {
    const double wall = monitor.is_object() ? monitor.value("wall_time_s", 0.0) : 0.0;
    summary["steps_per_s"] = wall > 0 ? static_cast<double>(facts.steps) / wall : 0.0;
    if (monitor.is_object()) {
      summary["max_step_wall_s"] = monitor.value("max_step_wall_s", 0.0);
      summary["slowest_step"] = monitor.value("slowest_step", 0L);
      summary["steps_over_100ms"] = monitor.value("steps_over_100ms", 0L);
    }
  } else {
    summary["deadline_misses"] = total.deadline_misses;
    const double miss_ratio = total.ticks > 0 ? static_cast<double>(total.deadline_misses) /
                                                    static_cast<double>(total.ticks)
                                              : 0.0;
    summary["deadline_miss_ratio"] = miss_ratio;
    // An overloaded machine runs another closed loop than the scenario's (late commands,
    // halts): say so, whatever --quiet, and record it.
    summary["overloaded"] = miss_ratio > kOverloadedMissRatio;
    if (miss_ratio > kOverloadedMissRatio) {
      std::fprintf(stderr,
                   "formation run: warning: %.1f %% of the deadlines were missed (more than "
                   "%.0f %%): this machine did not keep up with dt = %g s for %d robots, so the "
                   "loop that ran is not the scenario's; compare it with formation sim, or run "
                   "fewer robots, a longer dt_s or --mode lockstep\n",
                   100.0 * miss_ratio, 100.0 * kOverloadedMissRatio,
                   read_json(dir / "manifest.json").value("dt_s", 0.0), facts.robots);
    }
    // Per-plant percentiles: the median of the p50s and the worst p99.
    summary["latency_p50_s"] = percentile(lat50, 50);
    summary["latency_p99_s"] = lat99.empty() ? 0.0 : *std::max_element(lat99.begin(), lat99.end());
    summary["age_p50_s"] = percentile(age50, 50);
  }

  // links.csv from the agents' link rows, in the order `formation sim` writes them.
  std::vector<io::LinkRow> rows;
  for (int i = 0; i < facts.robots; ++i) {
    const nlohmann::json j =
        read_json(dir / "logs" / ("agent" + std::to_string(i) + ".stats.json"));
    if (!j.is_object() || !j.contains("link_rows")) continue;
    for (const auto& r : j["link_rows"]) {
      rows.push_back({r["from"], r["to"], r["sent"], r["delivered"], r["dropped"], r["delayed"],
                      r["age_mean_s"], r["age_p50_s"], r["age_p99_s"]});
    }
  }
  const io::LinkTotals links = io::write_links_csv(dir, rows);
  // controller_state.csv from the agents' files (output.controller_state_every > 0).
  io::merge_controller_state(dir, facts.robots);
  io::merge_plant_state(dir, facts.robots);  // output.plant_state_every > 0
  summary["delivery_ratio"] = links.delivery_ratio;
  summary["age_mean_s"] = links.age_mean_s;
  summary["age_p99_s"] = links.age_p99_s;  // the worst link's p99, as `formation sim` writes it
  if (!facts.process_events.empty()) {
    add_process_events(summary, facts.process_events,
                       monitor.is_object()
                           ? monitor.value("liveliness_events", nlohmann::json::array())
                           : nlohmann::json::array(),
                       formation_rms_series(dir));
  }
  const fs::path tmp = dir / "summary.json.tmp";
  {
    std::ofstream out(tmp);
    out << summary.dump(2) << "\n";
  }
  fs::rename(tmp, dir / "summary.json");
  return true;
}

void print_run_summary(const fs::path& dir) {
  const nlohmann::json s = read_json(dir / "summary.json");
  if (!s.is_object()) return;
  auto num = [&](const char* k) {
    return s.contains(k) && s[k].is_number() ? s[k].get<double>() : 0.0;
  };
  std::printf("run directory        %s\n", dir.c_str());
  const std::string delivery =
      s.contains("delivery") ? " (" + s.value("delivery", "?") + " data)" : std::string();
  std::printf("mode                 %s over %s%s, domain %d, run %s\n",
              s.value("mode", "?").c_str(), s.value("transport", "?").c_str(), delivery.c_str(),
              s.value("domain", -1), s.value("run_id", "?").c_str());
  std::printf("steps                %ld (%.6g s simulated, %.3f s wall)\n", s.value("steps", 0L),
              num("sim_time_s"), num("wall_time_s"));
  std::printf("formation error      rms %.6g m, max %.6g m, final %.6g m\n",
              num("rms_formation_error"), num("max_formation_error"), num("final_formation_error"));
  std::printf("tracking error       rms %.6g m, max %.6g m, final %.6g m\n",
              num("rms_tracking_error"), num("max_tracking_error"), num("final_tracking_error"));
  std::printf("indices              MSE %.6g m^2, IAE %.6g m s, ISE %.6g m^2 s, ITAE %.6g m s^2\n",
              num("mse"), num("iae"), num("ise"), num("itae"));
  if (s.value("mode", "") == "lockstep") {
    std::printf(
        "throughput           %.0f steps/s (slowest step %.1f ms), all matched %.3f s after "
        "launch\n",
        num("steps_per_s"), 1e3 * num("max_step_wall_s"), num("launch_to_matched_s"));
    std::printf(
        "lost-sample recovery %.0f samples re-sent on request (%.0f requests), %.0f full "
        "re-sends\n",
        num("lockstep_resent_on_request"), num("lockstep_resend_requests"),
        num("lockstep_resends"));
  } else {
    std::printf(
        "realtime             deadline misses %.0f (ratio %.3g), latency p50 %.3g ms p99 %.3g ms\n",
        num("deadline_misses"), num("deadline_miss_ratio"), 1e3 * num("latency_p50_s"),
        1e3 * num("latency_p99_s"));
  }
  std::printf("halted steps         %.0f, link drops %.0f, invalid samples dropped %.0f\n",
              num("halted_steps"), num("link_dropped"), num("invalid_samples_dropped"));
  if (s.contains("teardown_aborts") && !s["teardown_aborts"].empty()) {
    std::printf("teardown aborts      %zu (after finishing; results complete)\n",
                s["teardown_aborts"].size());
  }
}

}  // namespace formation::cli

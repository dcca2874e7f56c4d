#include "launcher/view.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "core/metrics/metrics.hpp"
#include "launcher/commands.hpp"
#include "process/node.hpp"
#include "scenario/build.hpp"
#include "scenario/scenario.hpp"
#include "view/server.hpp"

namespace formation::cli {

namespace fs = std::filesystem;

namespace {

/// A CSV file with a header: its columns by name, its rows as text fields.
struct Csv {
  fs::path file;
  std::map<std::string, std::size_t> column;
  std::vector<std::vector<std::string>> rows;

  std::size_t at(const std::string& name) const {
    auto it = column.find(name);
    if (it == column.end()) throw std::runtime_error(file.string() + " has no column " + name);
    return it->second;
  }
};

/// Splits one CSV line (fields in quotes may hold commas and doubled quotes).
std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        out.back() += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        out.back() += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      out.emplace_back();
    } else {
      out.back() += c;
    }
  }
  return out;
}

Csv read_csv(const fs::path& file) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error("cannot read " + file.string());
  Csv csv;
  csv.file = file;
  std::string line;
  if (!std::getline(in, line)) throw std::runtime_error(file.string() + " is empty");
  const auto header = split_csv(line);
  for (std::size_t i = 0; i < header.size(); ++i) csv.column[header[i]] = i;
  while (std::getline(in, line)) {
    if (!line.empty()) csv.rows.push_back(split_csv(line));
  }
  return csv;
}

double num(const std::vector<std::string>& row, std::size_t i) {
  return i < row.size() ? std::strtod(row[i].c_str(), nullptr) : NAN;
}

nlohmann::json read_json(const fs::path& file) {
  std::ifstream in(file);
  if (!in) return nullptr;
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  return j.is_discarded() ? nlohmann::json(nullptr) : j;
}

/// The run's description (as the monitor's /api/run) and its frames, from the files.
struct Replay {
  nlohmann::json run;
  nlohmann::json frames = nlohmann::json::array();
  std::vector<view::HistoryPoint> history;
};

Replay load_replay(const fs::path& dir, std::size_t max_frames) {
  const scenario::Scenario sc = scenario::load_scenario((dir / "scenario.yaml").string(), {});
  const int n = static_cast<int>(sc.robot_count);
  const nlohmann::json summary = read_json(dir / "summary.json");
  const nlohmann::json manifest = read_json(dir / "manifest.json");
  const std::string time_mode =
      manifest.is_object() ? manifest.value("mode", std::string("sim")) : std::string("sim");

  std::vector<std::pair<int, int>> edges;
  for (const auto& [i, j] : graph_edges(sc.adjacency)) edges.push_back({j, i});
  nlohmann::json edge_list = nlohmann::json::array(), totals = nlohmann::json::array();
  std::map<std::pair<int, int>, nlohmann::json> link_rows;
  if (fs::exists(dir / "links.csv")) {
    const Csv links = read_csv(dir / "links.csv");
    const auto f = links.at("from"), t = links.at("to"), r = links.at("delivery_ratio"),
               a = links.at("age_mean_s");
    for (const auto& row : links.rows) {
      link_rows[{static_cast<int>(num(row, f)), static_cast<int>(num(row, t))}] = {num(row, r),
                                                                                   num(row, a)};
    }
  }
  for (const auto& e : edges) {
    edge_list.push_back({e.first, e.second});
    auto it = link_rows.find(e);
    totals.push_back(it == link_rows.end() ? nlohmann::json{nullptr, nullptr} : it->second);
  }

  nlohmann::json faults = nlohmann::json::array();
  if (fs::exists(dir / "faults.csv")) {
    const Csv fc = read_csv(dir / "faults.csv");
    const auto src = fc.column.count("source") ? fc.at("source") : std::size_t(-1);
    const auto cmd = fc.at("command"), t = fc.at("t_s");
    for (const auto& row : fc.rows) {
      faults.push_back({{"t_s", num(row, t)},
                        {"source", src < row.size() ? row[src] : ""},
                        {"command", cmd < row.size() ? row[cmd] : ""}});
    }
  }
  // Liveliness events of the monitor (realtime): a process is dead from "lost" to "alive".
  nlohmann::json events = nlohmann::json::array();
  const nlohmann::json monitor = read_json(dir / "logs" / "monitor.stats.json");
  if (monitor.is_object()) events = monitor.value("liveliness_events", events);

  Replay r;
  r.run = {
      {"source", "replay"},
      {"name", sc.name},
      {"run_dir", fs::absolute(dir).string()},
      {"time_mode", time_mode},
      {"robots", n},
      {"dt_s", sc.dt_s},
      {"duration_s", sc.duration_s},
      {"stale_s", sc.stale_timeout_s},
      {"edges", edge_list},
      {"link_totals", totals},
      {"faults", faults},
      {"controls", false},
      {"actions", false},
      {"totals",
       summary.is_object()
           ? nlohmann::json{{"deadline_misses", summary.value("deadline_misses", nlohmann::json())},
                            {"link_dropped", summary.value("link_dropped", nlohmann::json())},
                            {"halted_steps", summary.value("halted_steps", nlohmann::json())}}
           : nlohmann::json()}};

  const Csv metrics = read_csv(dir / "metrics.csv");
  const auto mk = metrics.at("step"), mt = metrics.at("t_s"), lx = metrics.at("leader_x_m"),
             ly = metrics.at("leader_y_m"), ef = metrics.at("formation_rms_m"),
             et = metrics.at("tracking_rms_m");
  std::map<long, std::size_t> metric_of_step;
  for (std::size_t i = 0; i < metrics.rows.size(); ++i) {
    const auto& row = metrics.rows[i];
    metric_of_step[static_cast<long>(num(row, mk))] = i;
    r.history.push_back({num(row, mt), num(row, ef), num(row, et), num(row, lx), num(row, ly)});
  }

  const Csv states = read_csv(dir / "states.csv");
  const auto sk = states.at("step"), sr = states.at("robot"), sx = states.at("x_m"),
             sy = states.at("y_m"), sth = states.at("theta_rad"), sxd = states.at("xd_m"),
             syd = states.at("yd_m");
  const std::size_t steps = states.rows.size() / std::max(n, 1);
  if (steps == 0 || metrics.rows.empty())
    throw std::runtime_error(dir.string() + ": states.csv or metrics.csv has no rows");
  std::vector<bool> has_heading;  // as the monitor's frames: a heading only for a body that has one
  for (int i = 0; i < n; ++i) {
    const auto names = scenario::make_plant(sc, i)->state_names();
    has_heading.push_back(std::find(names.begin(), names.end(), "theta_rad") != names.end());
  }
  const std::size_t stride = std::max<std::size_t>(1, (steps + max_frames - 1) / max_frames);
  std::vector<std::size_t> shown;  // every stride-th row of states.csv, and the last
  for (std::size_t s = 0; s < steps; s += stride) shown.push_back(s);
  if (shown.back() != steps - 1) shown.push_back(steps - 1);
  for (const std::size_t s : shown) {
    const std::size_t base = s * static_cast<std::size_t>(n);
    const long k = static_cast<long>(num(states.rows[base], sk));
    auto m = metric_of_step.find(k);
    if (m == metric_of_step.end()) continue;
    const auto& mrow = metrics.rows[m->second];
    const double t = num(mrow, mt);
    nlohmann::json p = nlohmann::json::array(), d = nlohmann::json::array();
    for (int i = 0; i < n; ++i) {
      const auto& row = states.rows[base + static_cast<std::size_t>(i)];
      if (static_cast<int>(num(row, sr)) != i)
        throw std::runtime_error(dir.string() +
                                 "/states.csv: rows are not step by step, robot by robot");
      nlohmann::json xy = {num(row, sx), num(row, sy)};
      if (has_heading[static_cast<std::size_t>(i)]) xy.push_back(num(row, sth));
      p.push_back(std::move(xy));
      d.push_back({num(row, sxd), num(row, syd)});
    }
    std::map<std::string, bool> dead;
    for (const auto& ev : events) {
      if (ev.value("t_s", 0.0) <= t)
        dead[ev.value("process", std::string())] = ev.value("event", std::string()) == "lost";
    }
    nlohmann::json dead_list = nlohmann::json::array();
    for (const auto& [name, is_dead] : dead) {
      if (is_dead) dead_list.push_back(name);
    }
    r.frames.push_back({{"k", k},
                        {"t", t},
                        {"leader", {num(mrow, lx), num(mrow, ly)}},
                        {"p", p},
                        {"d", d},
                        {"ef", num(mrow, ef)},
                        {"et", num(mrow, et)},
                        {"dead", dead_list}});
  }
  return r;
}

}  // namespace

int run_view(const ViewOptions& o) {
  const fs::path dir(o.run_dir);
  view::ServerOptions so{o.address, o.port, o.allow_remote};
  try {
    view::check_address(so, "--allow-remote");
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "formation view: %s\n", e.what());
    return kExitBadInput;
  }
  for (const char* f : {"scenario.yaml", "states.csv", "metrics.csv"}) {
    if (!fs::is_regular_file(dir / f)) {
      std::fprintf(stderr, "formation view: %s is no run directory: it has no %s\n",
                   o.run_dir.c_str(), f);
      return kExitBadInput;
    }
  }
  Replay replay;
  try {
    replay = load_replay(dir, static_cast<std::size_t>(o.max_frames));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "formation view: %s\n", e.what());
    return kExitBadInput;
  }
  std::unique_ptr<view::Server> server;
  try {
    server = std::make_unique<view::Server>(so, replay.run);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "formation view: %s\n", e.what());
    return kExitFailure;
  }
  server->set_replay(std::move(replay.frames), std::move(replay.history));
  process::install_signal_handlers();
  std::printf("formation view: replaying %s at %s (Ctrl-C ends)\n", o.run_dir.c_str(),
              server->url().c_str());
  std::fflush(stdout);
  server->wait([] { return process::signal_received(); });
  return kExitOk;
}

}  // namespace formation::cli

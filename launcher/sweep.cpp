#include "launcher/sweep.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "core/graph.hpp"
#include "core/sim/simulator.hpp"
#include "dds/participant.hpp"
#include "io/run_dir.hpp"
#include "launcher/commands.hpp"
#include "scenario/build.hpp"
#include "scenario/scenario.hpp"

namespace formation::cli {

namespace fs = std::filesystem;

namespace {

/// The summary fields of a sweep row, in column order: identical for both engines.
const std::vector<std::string> kColumns = {
    "steps", "sim_time_s", "rms_formation_error", "max_formation_error", "final_formation_error",
    "rms_tracking_error", "max_tracking_error", "final_tracking_error", "mse", "iae", "ise", "itae",
    "settling_time_s", "formation_settling_time_s", "control_effort", "chattering",
    "formation_growth_rate", "delivery_ratio", "age_mean_s", "age_p99_s"};

struct Point {
  int index = 0;
  std::vector<std::string> values;  // one per vary key
  long seed = 0;
  std::vector<std::string> overrides;  // vary + seed, on top of the base overrides
};


std::string json_cell(const nlohmann::json& v) {
  if (v.is_null()) return "nan";  // NaN/inf are stored as null in JSON
  if (v.is_number_integer()) return std::to_string(v.get<long long>());
  if (v.is_number()) return io::format_double(v.get<double>());
  if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
  return v.dump();
}

/// One in-process run; returns the summary JSON (without wall time).
nlohmann::json run_point_sim(const std::string& file, const std::vector<std::string>& overrides) {
  const scenario::Scenario sc = scenario::load_scenario(file, overrides);
  Simulator sim(scenario::make_sim_setup(sc));
  nlohmann::json j = nlohmann::json::parse(io::summary_json(run_to_end(sim), 0.0));
  // Link totals the same way the run directory computes them.
  const auto rows = io::link_rows(sim, sc.dt_s);
  std::uint64_t sent = 0, delivered = 0;
  double age_sum = 0.0, age_p99 = 0.0;
  for (const auto& r : rows) {
    sent += r.sent;
    delivered += r.delivered;
    age_sum += r.age_mean_s;
    age_p99 = std::max(age_p99, r.age_p99_s);
  }
  j["delivery_ratio"] = sent ? static_cast<double>(delivered) / static_cast<double>(sent) : 1.0;
  j["age_mean_s"] = rows.empty() ? 0.0 : age_sum / static_cast<double>(rows.size());
  j["age_p99_s"] = age_p99;
  return j;
}

/// One distributed lockstep run through `formation run`; returns its summary.json.
nlohmann::json run_point_distributed(const std::string& file, const std::vector<std::string>& overrides,
                                     const fs::path& run_dir, int domain) {
  std::error_code ec;
  fs::remove_all(run_dir, ec);
  std::vector<std::string> args = {(fs::read_symlink("/proc/self/exe").parent_path() / "formation").string(),
                                   "run", file, "--quiet", "--out", run_dir.string(), "--domain",
                                   std::to_string(domain)};
  for (const auto& o : overrides) {
    args.push_back("--set");
    args.push_back(o);
  }
  const pid_t pid = fork();
  if (pid == 0) {
    const std::string log = (run_dir.parent_path() / (run_dir.filename().string() + ".log")).string();
    std::FILE* f = std::fopen(log.c_str(), "w");
    if (f != nullptr) {
      dup2(fileno(f), STDOUT_FILENO);
      dup2(fileno(f), STDERR_FILENO);
    }
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    throw std::runtime_error("formation run failed for point " + run_dir.filename().string() + " (see " +
                             run_dir.string() + ".log)");
  }
  std::ifstream in(run_dir / "summary.json");
  return nlohmann::json::parse(in);
}

std::string eta_text(double seconds) {
  const long s = std::lround(seconds);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%02ld:%02ld", s / 60, s % 60);
  return buf;
}

}  // namespace

std::pair<std::string, std::vector<std::string>> parse_vary(const std::string& spec) {
  const auto eq = spec.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 >= spec.size()) {
    throw std::invalid_argument("--vary " + spec + ": expected key=start:step:stop or key=v1,v2,...");
  }
  const std::string key = spec.substr(0, eq);
  const std::string rhs = spec.substr(eq + 1);
  std::vector<std::string> values;
  if (rhs.find(':') != std::string::npos) {
    double a = 0, step = 0, b = 0;
    char c1 = 0, c2 = 0;
    std::istringstream is(rhs);
    if (!(is >> a >> c1 >> step >> c2 >> b) || c1 != ':' || c2 != ':' || !is.eof()) {
      throw std::invalid_argument("--vary " + spec + ": cannot read start:step:stop");
    }
    if (!(step > 0.0) || b < a) throw std::invalid_argument("--vary " + spec + ": needs step > 0 and stop >= start");
    const long n = static_cast<long>(std::floor((b - a) / step + 1e-9)) + 1;
    if (n > 100000) throw std::invalid_argument("--vary " + spec + ": more than 100000 values");
    for (long k = 0; k < n; ++k) {
      // 12 significant digits: 0.4, not 0.39999999999999997 (the value is also the --set text).
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.12g", a + static_cast<double>(k) * step);
      values.push_back(buf);
    }
  } else {
    std::string item;
    std::istringstream is(rhs);
    while (std::getline(is, item, ',')) {
      if (item.empty()) throw std::invalid_argument("--vary " + spec + ": empty value");
      values.push_back(item);
    }
  }
  return {key, values};
}

std::pair<int, int> parse_shard(const std::string& spec) {
  const auto slash = spec.find('/');
  int i = 0, n = 0;
  const char* end = spec.data() + spec.size();
  if (slash == std::string::npos ||
      std::from_chars(spec.data(), spec.data() + slash, i).ptr != spec.data() + slash ||
      std::from_chars(spec.data() + slash + 1, end, n).ptr != end || slash == 0 ||
      slash + 1 == spec.size() || n < 1 || n > 100000 || i < 1 || i > n) {
    throw std::invalid_argument("--shard " + spec + ": want i/n with 1 <= i <= n (e.g. 3/8)");
  }
  return {i, n};
}

int run_sweep(const SweepOptions& o) {
  if (o.engine != "sim" && o.engine != "run") {
    std::fprintf(stderr, "formation sweep: --engine must be sim or run\n");
    return kExitBadInput;
  }
  std::pair<int, int> shard{1, 1};
  if (!o.shard.empty()) {
    try {
      shard = parse_shard(o.shard);
    } catch (const std::invalid_argument& e) {
      std::fprintf(stderr, "formation sweep: %s\n", e.what());
      return kExitBadInput;
    }
    if (!o.merge.empty()) {
      std::fprintf(stderr,
                   "formation sweep: --shard runs points, --merge gathers them: not both\n");
      return kExitBadInput;
    }
  }
  for (const std::string& m : o.merge) {
    if (!fs::is_directory(fs::path(m) / "points")) {
      std::fprintf(stderr, "formation sweep: --merge %s: not a sweep directory (no points/)\n",
                   m.c_str());
      return kExitBadInput;
    }
  }
  std::vector<std::pair<std::string, std::vector<std::string>>> grid;
  try {
    for (const auto& v : o.vary) grid.push_back(parse_vary(v));
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "formation sweep: %s\n", e.what());
    return kExitBadInput;
  }
  scenario::Scenario base;
  try {
    base = scenario::load_scenario(o.scenario, o.overrides);
  } catch (const scenario::ScenarioError& e) {
    std::fprintf(stderr, "formation: %s\n", e.what());
    return kExitBadInput;
  }

  if (base.has_process_faults()) {
    std::fprintf(stderr, "formation sweep: %s: faults: kill / restart events need formation run --mode realtime\n",
                 o.scenario.c_str());
    return kExitBadInput;
  }
  // The grid, seeds innermost.
  std::vector<Point> points;
  std::vector<std::size_t> idx(grid.size(), 0);
  while (true) {
    for (int s = 0; s < o.seeds; ++s) {
      Point p;
      p.index = static_cast<int>(points.size());
      for (std::size_t g = 0; g < grid.size(); ++g) {
        p.values.push_back(grid[g].second[idx[g]]);
        p.overrides.push_back(grid[g].first + "=" + grid[g].second[idx[g]]);
      }
      p.seed = static_cast<long>(base.seed) + s;
      p.overrides.push_back("seed=" + std::to_string(p.seed));
      points.push_back(p);
    }
    std::size_t g = grid.size();
    while (g > 0) {
      --g;
      if (++idx[g] < grid[g].second.size()) break;
      idx[g] = 0;
      if (g == 0) {
        g = grid.size() + 1;
        break;
      }
    }
    if (grid.empty() || g == grid.size() + 1) break;
  }
  // Validate every point before running any (a bad value stops the sweep with exit 2).
  for (const Point& p : points) {
    std::vector<std::string> all = o.overrides;
    all.insert(all.end(), p.overrides.begin(), p.overrides.end());
    try {
      (void)scenario::make_sim_setup(scenario::load_scenario(o.scenario, all));
    } catch (const scenario::ScenarioError& e) {
      std::fprintf(stderr, "formation sweep: point %d: %s\n", p.index, e.what());
      return kExitBadInput;
    } catch (const std::invalid_argument& e) {
      std::fprintf(stderr, "formation sweep: point %d: %s\n", p.index, e.what());
      return kExitBadInput;
    }
  }

  const fs::path dir = o.out.empty()
                           ? fs::path(base.output_dir) / ("sweep-" + base.name + "-" + io::utc_stamp(std::chrono::system_clock::now()))
                           : fs::path(o.out);
  fs::create_directories(dir / "points");
  fs::create_directories(dir / "plots");

  std::vector<nlohmann::json> results(points.size());
  std::vector<bool> done(points.size(), false);
  int resumed = 0;
  // Finished points: this directory's (a resumed sweep), then the merged shards' (copied in,
  // so the merged directory holds every point it reports).
  std::vector<fs::path> sources{dir};
  for (const std::string& m : o.merge) sources.emplace_back(m);
  for (const Point& p : points) {
    const std::string name = std::to_string(p.index) + ".json";
    std::vector<std::string> all = o.overrides;
    all.insert(all.end(), p.overrides.begin(), p.overrides.end());
    for (const fs::path& source : sources) {
      std::ifstream in(source / "points" / name);
      if (!in) continue;
      const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
      if (!j.is_discarded() && j.value("overrides", std::vector<std::string>{}) == all &&
          j.value("engine", "") == o.engine && j.value("scenario", "") == o.scenario) {
        results[p.index] = j["summary"];
        done[p.index] = true;
        ++resumed;
        if (source != dir) std::ofstream(dir / "points" / name) << j.dump(1) << "\n";
        break;
      }
    }
  }
  if (!o.merge.empty()) {
    std::string missing;
    int count = 0;
    for (const Point& p : points) {
      if (done[p.index]) continue;
      if (++count <= 10) missing += (missing.empty() ? "" : ", ") + std::to_string(p.index);
    }
    if (count > 0) {
      std::fprintf(stderr,
                   "formation sweep: --merge: %d of %zu points are in none of the directories "
                   "(points %s%s; same scenario, --vary, --seeds, --set and --engine as the "
                   "shards?)\n",
                   count, points.size(), missing.c_str(), count > 10 ? ", ..." : "");
      return kExitBadInput;
    }
  }
  // A shard runs only its points; the others count as done for it.
  std::vector<bool> theirs(points.size(), false);
  for (const Point& p : points) {
    if (p.index % shard.second != shard.first - 1 && !done[p.index]) {
      theirs[p.index] = true;
      done[p.index] = true;
    }
  }
  const long shard_points = std::count(theirs.begin(), theirs.end(), false);
  int shard_resumed = 0;  // of this shard's points
  for (std::size_t i = 0; i < points.size(); ++i) shard_resumed += !theirs[i] && done[i];
  if (!o.quiet) {
    std::fprintf(stderr, "formation sweep: %zu points (%zu values x %d seeds), engine %s, %d jobs, %d already done, in %s\n",
                 points.size(), points.size() / std::max(1, o.seeds), o.seeds, o.engine.c_str(), o.jobs, resumed,
                 dir.c_str());
    if (!o.shard.empty())
      std::fprintf(stderr, "formation sweep: shard %d/%d: %ld of the points\n", shard.first,
                   shard.second, shard_points);
  }

  const int domain_base = o.domain_base >= 0 ? o.domain_base : dds::random_domain_id() % 200;
  std::atomic<std::size_t> next{0};
  std::mutex mutex;
  std::string failure;
  int finished = shard_resumed;
  const auto t0 = std::chrono::steady_clock::now();
  int ran = 0;
  auto worker = [&](int slot) {
    while (true) {
      const std::size_t i = next.fetch_add(1);
      if (i >= points.size()) return;
      if (done[i]) continue;
      {
        std::lock_guard<std::mutex> lock(mutex);
        if (!failure.empty()) return;
      }
      const Point& p = points[i];
      std::vector<std::string> all = o.overrides;
      all.insert(all.end(), p.overrides.begin(), p.overrides.end());
      nlohmann::json summary;
      try {
        summary = o.engine == "sim"
                      ? run_point_sim(o.scenario, all)
                      : run_point_distributed(o.scenario, all, dir / "points" / (std::to_string(p.index) + "-run"),
                                              (domain_base + slot) % 233);
        if (o.engine == "run" && !o.keep_runs) {
          std::error_code ec;
          fs::remove_all(dir / "points" / (std::to_string(p.index) + "-run"), ec);
          fs::remove(dir / "points" / (std::to_string(p.index) + "-run.log"), ec);
        }
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(mutex);
        if (failure.empty()) failure = "point " + std::to_string(p.index) + ": " + e.what();
        return;
      }
      nlohmann::json record{{"overrides", all}, {"engine", o.engine}, {"scenario", o.scenario}, {"summary", summary}};
      {
        std::ofstream out(dir / "points" / (std::to_string(p.index) + ".json"));
        out << record.dump(1) << "\n";
      }
      std::lock_guard<std::mutex> lock(mutex);
      results[i] = summary;
      done[i] = true;
      ++finished;
      ++ran;
      if (!o.quiet) {
        const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        const double eta = elapsed / ran * static_cast<double>(shard_points - finished);
        const int width = 30;
        const int filled = static_cast<int>(width * finished / std::max(1L, shard_points));
        std::fprintf(stderr, "%s[%s%s] %d/%ld points  elapsed %s  ETA %s%s",
                     isatty(STDERR_FILENO) ? "\r" : "", std::string(filled, '#').c_str(),
                     std::string(width - filled, '.').c_str(), finished, shard_points,
                     eta_text(elapsed).c_str(), eta_text(eta).c_str(),
                     isatty(STDERR_FILENO) ? "" : "\n");
        std::fflush(stderr);
      }
    }
  };
  std::vector<std::thread> threads;
  for (int s = 0; s < std::max(1, o.jobs); ++s) threads.emplace_back(worker, s);
  for (auto& t : threads) t.join();
  if (!o.quiet && isatty(STDERR_FILENO)) std::fprintf(stderr, "\n");
  if (!failure.empty()) {
    std::fprintf(stderr, "formation sweep: %s (finished points are kept; rerun to resume)\n", failure.c_str());
    return kExitFailure;
  }
  if (std::find(theirs.begin(), theirs.end(), true) != theirs.end()) {
    // A shard: its points are in dir/points; sweep.csv comes from the merge.
    if (!o.quiet) {
      std::printf("sweep directory      %s\n", dir.c_str());
      std::printf(
          "shard                %d/%d: %ld of %zu points (%d run now, %d resumed); merge the "
          "shards with the same command, --merge DIR for each, and no --shard\n",
          shard.first, shard.second, shard_points, points.size(), ran, shard_resumed);
      std::fflush(stdout);
    }
    return kExitOk;
  }

  // sweep.csv
  {
    std::ofstream csv(dir / "sweep.csv");
    csv << "point";
    for (const auto& g : grid) csv << "," << g.first;
    csv << ",seed";
    for (const auto& c : kColumns) csv << "," << c;
    csv << "\n";
    for (const Point& p : points) {
      csv << p.index;
      for (const auto& v : p.values) csv << "," << v;
      csv << "," << p.seed;
      for (const auto& c : kColumns) {
        csv << "," << (results[p.index].contains(c) ? json_cell(results[p.index][c]) : "nan");
      }
      csv << "\n";
    }
  }

  // Theory: the critical uniform delay of symmetric-delay single-integrator consensus on an
  // undirected graph (Olfati-Saber & Murray 2004), when that is what the sweep varies.
  nlohmann::json meta{{"scenario", o.scenario}, {"engine", o.engine}, {"seeds", o.seeds}, {"metric", o.metric},
                      {"overrides", o.overrides}};
  nlohmann::json vary = nlohmann::json::array();
  for (const auto& g : grid) vary.push_back({{"key", g.first}, {"values", g.second}});
  meta["vary"] = vary;
  const bool delay_sweep = !grid.empty() && grid[0].first == "network.delay_s";
  // The theorem's model exactly: no leader term, uniform constant delay on the neighbour
  // links only, nothing random, no other fault, single-integrator points.
  const auto& net = base.network;
  const bool model_is_theory = base.consensus.order == ConsensusOrder::kSingle && base.consensus.kp == 0.0 &&
                               base.consensus_law == "linear" &&
                               net.symmetric_delay &&
                               net.applies_to == std::vector<std::string>{"neighbour"} && net.defaults.jitter == "none" &&
                               net.defaults.loss == "none" && net.defaults.outages.empty() && net.links.empty() &&
                               net.partitions.empty() && base.faults.empty() && base.plant.model == "single_integrator" &&
                               is_symmetric(base.adjacency);
  if (delay_sweep && model_is_theory) {
    const double tau = delay_margin_s(base.adjacency, base.pinning());
    meta["theory"] = {{"critical_delay_s", tau},
                      {"formula", "pi / (2 lambda_max(L + diag(b))), symmetric uniform delay, single integrator"}};
    // The growth rate theory predicts at each delay of the grid: the rightmost characteristic root.
    nlohmann::json predicted = nlohmann::json::array();
    for (const std::string& value : grid[0].second) {
      const double delay = std::stod(value);
      predicted.push_back({{"delay_s", delay},
                           {"formation_growth_rate",
                            delay_consensus_growth_rate(base.adjacency, base.pinning(), delay)}});
    }
    meta["theory"]["growth_rate"] = {{"formula",
                                      "max over lambda > 0 of L + diag(b) of Re W_0(-lambda tau) / "
                                      "tau (rightmost root of s + lambda e^{-s tau} = 0)"},
                                     {"points", predicted}};
    // Measured: where the seed-mean growth rate of the formation error changes sign.
    std::vector<double> delays, rates;
    for (std::size_t v = 0; v < grid[0].second.size(); ++v) {
      double sum = 0.0;
      int count = 0;
      for (const Point& p : points) {
        if (p.values[0] != grid[0].second[v]) continue;
        const auto& r = results[p.index]["formation_growth_rate"];
        if (r.is_number()) {
          sum += r.get<double>();
          ++count;
        }
      }
      if (count > 0) {
        delays.push_back(std::stod(grid[0].second[v]));
        rates.push_back(sum / count);
      }
    }
    for (std::size_t k = 1; k < delays.size(); ++k) {
      if (rates[k - 1] < 0.0 && rates[k] >= 0.0) {
        const double crossing = delays[k - 1] + (delays[k] - delays[k - 1]) * (-rates[k - 1]) / (rates[k] - rates[k - 1]);
        meta["measured"] = {{"critical_delay_s", crossing},
                            {"method", "linear interpolation of the zero crossing of the seed-mean formation_growth_rate"},
                            {"relative_error", (crossing - tau) / tau}};
        break;
      }
    }
  }
  {
    std::ofstream out(dir / "sweep.json");
    out << meta.dump(2) << "\n";
  }
  if (!o.quiet) {
    std::printf("sweep directory      %s\n", dir.c_str());
    std::printf("points               %zu (%d run now, %d resumed)\n", points.size(), ran, resumed);
    if (meta.contains("theory")) {
      std::printf("critical delay       theory %.6g s", meta["theory"]["critical_delay_s"].get<double>());
      if (meta.contains("measured")) {
        std::printf(", measured %.6g s (%+.2f %%)", meta["measured"]["critical_delay_s"].get<double>(),
                    100.0 * meta["measured"]["relative_error"].get<double>());
      } else {
        std::printf(", no sign change of the growth rate inside the grid");
      }
      std::printf("\n");
    }
    std::fflush(stdout);
  }
  if (o.plot) {
    if (run_python_tool("plot_sweep.py", {dir.string(), "--metric", o.metric}, "sweep", o.quiet) != 0) {
      std::fprintf(stderr, "formation sweep: plotting failed\n");
      return kExitFailure;
    }
  }
  return kExitOk;
}

}  // namespace formation::cli

#include "launcher/commands.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <complex>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <stdexcept>

#include "core/catalog.hpp"
#include "core/graph.hpp"
#include "core/sim/simulator.hpp"
#include "io/controller_state.hpp"
#include "io/plant_state.hpp"
#include "io/run_dir.hpp"
#include "scenario/build.hpp"
#include "scenario/plugins.hpp"
#include "scenario/scenario.hpp"
#include "scenario/schema.hpp"

extern char** environ;

namespace formation::cli {

namespace fs = std::filesystem;
using scenario::Scenario;
using scenario::ScenarioError;

namespace {

/// Loads and fully builds a scenario (so that core's own checks run too). Prints the error
/// and returns false on bad input.

void print_summary(const Summary& s, double wall_s, const fs::path& dir) {
  auto opt = [](const std::optional<double>& v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.6g s", v.value_or(0.0));  // as the lines above
    return v ? std::string(buf) : std::string("not settled");
  };
  std::printf("run directory        %s\n", dir.c_str());
  std::printf("steps                %ld (%.6g s simulated, %.3f s wall)\n", s.steps, s.sim_time_s,
              wall_s);
  std::printf("formation error      rms %.6g m, max %.6g m, final %.6g m\n", s.rms_formation_error,
              s.max_formation_error, s.final_formation_error);
  std::printf("tracking error       rms %.6g m, max %.6g m, final %.6g m\n", s.rms_tracking_error,
              s.max_tracking_error, s.final_tracking_error);
  std::printf("indices              MSE %.6g m^2, IAE %.6g m s, ISE %.6g m^2 s, ITAE %.6g m s^2\n",
              s.mse, s.iae, s.ise, s.itae);
  std::printf("settling (2 %%)       tracking %s, formation %s\n", opt(s.settling_time_s).c_str(),
              opt(s.formation_settling_time_s).c_str());
  std::printf("control effort       %.6g (sum_i int |input|^2 dt), chattering %.6g\n",
              s.control_effort, s.chattering);
  if (std::isfinite(s.formation_growth_rate)) {
    std::printf("growth rate          %.6g 1/s (formation error, fitted over %.6g-%.6g s)\n",
                s.formation_growth_rate, s.formation_growth_fit_from_s,
                s.formation_growth_fit_to_s);
  } else {
    std::printf("growth rate          too little above the numerical floor to fit (%ld samples)\n",
                s.formation_growth_fit_samples);
  }
}

std::string python_interpreter() {
  if (const char* p = std::getenv("FORMATION_PYTHON")) return p;
  // Debian's interpreter has python3-matplotlib; a pyenv or venv python3 may not.
  if (fs::exists("/usr/bin/python3")) return "/usr/bin/python3";
  return "python3";
}

/// Bytes the kernel says a new process can have without swapping (MemAvailable); nothing if
/// /proc/meminfo does not say.
std::optional<double> available_memory_bytes() {
  std::ifstream in("/proc/meminfo");
  for (std::string line; std::getline(in, line);) {
    double kib = 0.0;
    if (std::sscanf(line.c_str(), "MemAvailable: %lf kB", &kib) == 1) return kib * 1024.0;
  }
  return std::nullopt;
}

/// A faulty configuration's longest delay and longest outage, in steps (what
/// estimate_memory_bytes needs); a link down for good is down to the end of the run.
void widen(SimSize& size, double delay_s, const std::vector<TimeWindow>& outages, double dt_s,
           long steps) {
  const auto to_steps = [&](double s) {
    return static_cast<long>(
        std::min(std::ceil(std::max(0.0, s) / dt_s), static_cast<double>(steps)));
  };
  double outage_s = 0.0;
  for (const TimeWindow& w : outages) outage_s = std::max(outage_s, w.end_s - w.start_s);
  size.in_flight_steps = std::max(size.in_flight_steps, to_steps(delay_s));
  size.max_age_steps = std::max(size.max_age_steps, to_steps(delay_s) + to_steps(outage_s));
}

/// The size of a scenario's simulation: which links can be faulty (a default that applies to
/// the kind, an override, a partition or a fault event of the kind makes every link of that
/// kind count as faulty, an upper bound) and how long their delays and outages get.
SimSize sim_size(const Scenario& sc) {
  SimSize size;
  size.robots = sc.robot_count;
  size.steps = sc.steps();
  const Eigen::MatrixXd& a = sc.adjacency;
  for (Eigen::Index i = 0; i < a.rows(); ++i) {
    for (Eigen::Index j = 0; j < a.cols(); ++j) {
      if (i != j && a(i, j) != 0.0) ++size.neighbour_links;
    }
  }
  const scenario::NetworkConfig& net = sc.network;
  const double dt = sc.dt_s;
  const long steps = size.steps;
  const bool defaults_faulty = !net.defaults.to_link_config().is_perfect();
  if (defaults_faulty) {
    widen(size, net.defaults.delay_s + net.defaults.jitter_s, net.defaults.outages, dt, steps);
  }
  for (const scenario::LinkOverride& o : net.links) {
    widen(size, o.fault.delay_s + o.fault.jitter_s, o.fault.outages, dt, steps);
  }
  for (const scenario::Partition& p : net.partitions) {
    widen(size, 0.0, {{p.start_s, p.end_s}}, dt, steps);
  }
  for (const scenario::FaultEvent& f : sc.faults) {
    if (!f.link) continue;
    const double down_s = f.link->down.value_or(false) ? sc.duration_s : 0.0;
    const double delay_s = f.link->delay_s.value_or(0.0) + f.link->jitter_s.value_or(0.0);
    widen(size, delay_s, {{0.0, down_s}}, dt, steps);
  }
  for (const std::string kind : {"neighbour", "leader", "plant", "command"}) {
    bool faulty =
        (defaults_faulty && net.applies(kind)) || (kind == "neighbour" && !net.partitions.empty());
    for (const scenario::LinkOverride& o : net.links) faulty = faulty || o.kind == kind;
    for (const scenario::FaultEvent& f : sc.faults) {
      faulty = faulty || (f.link && (f.link->kind == kind || f.link->kind == "all"));
    }
    if (faulty) size.faulty_links += kind == "neighbour" ? size.neighbour_links : size.robots;
  }
  return size;
}

}  // namespace

bool memory_fits(const Scenario& sc) {
  const std::optional<double> available = available_memory_bytes();
  if (!available) return true;
  const SimSize size = sim_size(sc);
  const double needed = estimate_memory_bytes(size);
  if (needed <= *available) return true;
  std::fprintf(
      stderr,
      "formation: %s: estimated memory %.1f GB for %ld robots and %ld links exceeds the %.1f GB "
      "available (MemAvailable in /proc/meminfo)\n",
      sc.file.c_str(), needed / 1e9, size.robots, size.neighbour_links, *available / 1e9);
  return false;
}

bool load_checked(const std::string& file, const std::vector<std::string>& overrides,
                  Scenario& out) {
  try {
    out = scenario::load_scenario(file, overrides);
    if (!memory_fits(out)) return false;  // before building it
    (void)scenario::make_sim_setup(out);  // core constructors validate what YAML cannot
    return true;
  } catch (const ScenarioError& e) {
    std::fprintf(stderr, "formation: %s\n", e.what());
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "formation: %s: %s\n", file.c_str(), e.what());
  }
  return false;
}

Summary simulate_to_dir(const Scenario& sc, const fs::path& dir, const std::string& command_line,
                        bool quiet) {
  Simulator sim(scenario::make_sim_setup(sc));
  io::RunInfo info;
  info.mode = "sim";
  info.command = command_line;
  for (const RobotSetup& r : sim.setup().robots) {
    info.plant_models.push_back(r.plant->model_name());
    info.input_names.push_back(r.plant->input_names());
    info.state_names.push_back(r.plant->state_names());
  }

  const auto start = std::chrono::steady_clock::now();
  auto next_progress = start + std::chrono::seconds(1);
  const long steps = sc.steps();
  const double duration = sc.duration_s;
  io::RunRecorder recorder(dir, sc, info);
  std::optional<io::ControllerStateWriter> controller_state;
  if (sc.controller_state_every > 0) controller_state.emplace(dir / "controller_state.csv");
  std::optional<io::ControllerStateWriter> plant_state;
  std::vector<std::vector<std::string>> plant_state_names;
  if (sc.plant_state_every > 0) {
    plant_state.emplace(dir / "plant_state.csv");
    for (int i = 0; i < sim.robot_count(); ++i)
      plant_state_names.push_back(io::plant_state_names(*sim.setup().robots[i].plant));
  }
  while (!sim.done()) {
    const StepRecord& rec = sim.step();
    recorder.record(rec, rec.k % sc.output_every == 0, true);
    if (controller_state && io::controller_state_due(rec.k, steps, sc.controller_state_every)) {
      for (int i = 0; i < sim.robot_count(); ++i)
        controller_state->write(rec.k, rec.t_s, i, sim.agent_runtime(i).agent());
    }
    if (plant_state && io::controller_state_due(rec.k, steps, sc.plant_state_every)) {
      for (int i = 0; i < sim.robot_count(); ++i) {
        const RobotRecord& r = rec.robots[i];
        plant_state->write_values(rec.k, rec.t_s, i, plant_state_names[i],
                                  io::plant_state_values(r.state, r.applied));
      }
    }
    if (!quiet && (rec.k & 255) == 0 && std::chrono::steady_clock::now() >= next_progress) {
      next_progress += std::chrono::seconds(1);
      std::fprintf(stderr,
                   "sim %.2f / %.2f s (%3.0f %%)  formation rms %.4g m  tracking rms %.4g m\n",
                   rec.t_s, duration, 100.0 * static_cast<double>(rec.k) / steps,
                   rec.metrics.formation_rms_m, rec.metrics.tracking_rms_m);
    }
  }
  recorder.record(sim.final_record(), true, false);
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const Summary summary = recorder.finish(wall);
  io::add_link_totals(dir, io::write_links_csv(dir, sim, sc.dt_s));
  if (!quiet) print_summary(summary, wall, dir);
  return summary;
}

int run_sim(const SimOptions& o) {
  Scenario sc;
  if (!load_checked(o.scenario, o.overrides, sc)) return kExitBadInput;
  if (sc.has_process_faults()) {
    std::fprintf(stderr,
                 "formation: %s: faults: kill / restart events need processes: use "
                 "formation run --mode realtime\n",
                 o.scenario.c_str());
    return kExitBadInput;
  }

  fs::path dir;
  try {
    dir = io::create_run_dir(sc.output_dir, sc.name, o.out);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "formation sim: %s\n", e.what());
    return kExitBadInput;
  }

  Summary summary;
  try {
    summary = simulate_to_dir(sc, dir, o.command_line, o.quiet);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "formation sim: %s\n", e.what());
    return kExitFailure;
  }
  std::fflush(stdout);
  if (o.plot) return run_plot(dir.string(), 5);
  return kExitOk;
}

int run_validate(const std::string& file, const std::vector<std::string>& overrides,
                 bool print_resolved) {
  Scenario sc;
  if (!load_checked(file, overrides, sc)) return kExitBadInput;
  if (print_resolved) {
    std::fputs(scenario::to_yaml(sc).c_str(), stdout);
  } else {
    std::printf("%s: ok (%ld robots, %s plant%s, %s consensus, %s graph, %ld steps of %g s)\n",
                file.c_str(), sc.robot_count, sc.plant.model.c_str(),
                sc.per_robot.empty() ? "" : " and per-robot plants/trackers",
                consensus_order_name(sc.consensus.order), sc.topology.c_str(), sc.steps(), sc.dt_s);
  }
  return kExitOk;
}

int run_graph(const std::string& file, const std::vector<std::string>& overrides) {
  Scenario sc;
  if (!load_checked(file, overrides, sc)) return kExitBadInput;
  const Eigen::MatrixXd& a = sc.adjacency;
  const Eigen::MatrixXd l = laplacian(a);
  const Eigen::VectorXd b = sc.pinning();
  Eigen::IOFormat fmt(6, 0, "  ", "\n", "  ", "");
  std::printf("graph: %s, %s, %ld robots\n", sc.topology.c_str(),
              sc.directed ? "directed" : "undirected", sc.robot_count);
  std::printf("adjacency A (a_ij != 0: robot i hears robot j):\n");
  std::cout << a.format(fmt) << "\n";
  std::printf("Laplacian L = D - A:\n");
  std::cout << l.format(fmt) << "\n";
  auto print_eigs = [](const char* label, const Eigen::VectorXcd& ev) {
    std::printf("%s:", label);
    for (int k = 0; k < ev.size(); ++k) {
      if (std::abs(ev(k).imag()) < 1e-12) {
        std::printf(" %.6g", ev(k).real());
      } else {
        std::printf(" %.6g%+.6gi", ev(k).real(), ev(k).imag());
      }
    }
    std::printf("\n");
  };
  print_eigs("eig(L)", sorted_eigenvalues(l));
  Eigen::MatrixXd lb = l;
  lb.diagonal() += b;
  print_eigs("eig(L + diag(b))", sorted_eigenvalues(lb));
  std::printf("pinning b_i = kp on pinned robots:");
  for (int i = 0; i < b.size(); ++i) std::printf(" %.6g", b(i));
  std::printf("\nconnected: %s\n", is_connected(a) ? "yes" : "no");
  if (is_symmetric(a)) {
    const double lmax = lambda_max_pinned(a, Eigen::VectorXd::Zero(a.rows()));
    const double lbmax = lambda_max_pinned(a, b);
    std::printf("lambda_max(L) = %.6g, lambda_max(L + diag(b)) = %.6g\n", lmax, lbmax);
    std::printf("delay margin, no leader      pi / (2 lambda_max(L))            = %.6g s\n",
                delay_margin_s(a, Eigen::VectorXd::Zero(a.rows())));
    std::printf("delay margin, with leader    pi / (2 (lambda_max(L) + kp))     = %.6g s\n",
                lmax + sc.consensus.kp > 0 ? kPi / (2.0 * (lmax + sc.consensus.kp)) : INFINITY);
    std::printf("delay margin, pinned         pi / (2 lambda_max(L + diag(b)))  = %.6g s\n",
                delay_margin_s(a, b));
    std::printf(
        "(x' = -M x(t - tau) with M = L, or L + diag(b) when the pinning term is delayed alike, "
        "is\n"
        " stable iff tau < pi / (2 lambda_max(M)): Olfati-Saber & Murray 2004, Thm. 10. network.\n"
        " symmetric_delay delays the neighbour terms only, so with kp = 0 it is this model "
        "exactly.)\n");
  } else {
    std::printf(
        "directed graph: the delay margins pi / (2 lambda_max) hold for undirected graphs "
        "only and are not printed\n");
  }
  return kExitOk;
}

fs::path executable_dir() {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path(".") : self.parent_path();
}

fs::path tools_dir() { return executable_dir().parent_path() / "share" / "formation" / "tools"; }

int run_python_tool(const std::string& script, std::vector<std::string> args, const char* command,
                    bool quiet) {
  const fs::path path = tools_dir() / script;
  if (!fs::is_regular_file(path)) {
    std::fprintf(stderr,
                 "formation %s: %s is missing (it is installed with formation, beside bin/)\n",
                 command, path.c_str());
    return kExitFailure;
  }
  const std::string python = python_interpreter();
  args.insert(args.begin(), {python, path.string()});
  std::vector<char*> argv;
  for (auto& s : args) argv.push_back(s.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  if (quiet) posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  pid_t pid = 0;
  const int spawned = posix_spawnp(&pid, python.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (spawned != 0) {
    std::fprintf(stderr, "formation %s: cannot start %s (apt-get install python3-matplotlib)\n",
                 command, python.c_str());
    return kExitFailure;
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return kExitFailure;
  }
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  return kExitFailure;
}

int run_plot(const std::string& run_dir, int snapshots) {
  if (!fs::is_directory(run_dir)) {
    std::fprintf(stderr, "formation plot: %s is not a directory\n", run_dir.c_str());
    return kExitBadInput;
  }
  return run_python_tool("plot_run.py", {run_dir, "--snapshots", std::to_string(snapshots)},
                         "plot");
}

namespace {

std::string number_text(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

std::string range_text(const Bounds& b) {
  const bool lo = b.min > -1e299;
  const bool hi = b.max < 1e299;
  if (!lo && !hi) return "any";
  std::string out = b.min_open ? "(" : "[";
  out += lo ? number_text(b.min) : "-inf";
  out += ", ";
  out += hi ? number_text(b.max) : "inf";
  out += hi ? (b.max_open ? ")" : "]") : ")";
  return out;
}

std::string signal_text(const SignalSpec& s) {
  if (s.kind == "constant") return number_text(s.offset);
  return "{kind: " + s.kind + ", ...}";
}

/// One markdown row per field: key, default, range, meaning.
class FieldTable final : public FieldVisitor {
 public:
  std::vector<std::string> rows;
  void number(const std::string& key, double& v, const Bounds& b,
              const std::string& help) override {
    add(key, number_text(v), range_text(b), help);
  }
  void numbers(const std::string& key, std::span<double* const> parts, const Bounds& b,
               const std::string& help) override {
    std::string d = "[";
    for (std::size_t i = 0; i < parts.size(); ++i) d += (i ? ", " : "") + number_text(*parts[i]);
    add(key, d + "]", range_text(b), help);
  }
  void integer(const std::string& key, long& v, const Bounds& b, const std::string& help) override {
    add(key, number_text(static_cast<double>(v)), range_text(b), help);
  }
  void flag(const std::string& key, bool& v, const std::string& help) override {
    add(key, v ? "true" : "false", "true, false", help);
  }
  void points(const std::string& key, std::vector<Vec2>& v, std::size_t min_points,
              const std::string& help) override {
    add(key, v.empty() ? "req" : std::to_string(v.size()) + " points",
        ">= " + std::to_string(min_points) + " points [x, y]", help);
  }
  void signal(const std::string& key, SignalSpec& v, const std::string& help) override {
    add(key, signal_text(v), "a number or {kind: constant | sinusoid | random, ...}", help);
  }
  void begin_group(const std::string& key, const std::string& help) override {
    add(key, "{}", "map", help);
    prefix_.push_back(key + ".");
  }
  void end_group() override { prefix_.pop_back(); }

 private:
  void add(const std::string& key, const std::string& def, const std::string& range,
           const std::string& help) {
    std::string full;
    for (const std::string& p : prefix_) full += p;
    rows.push_back("| `" + full + key + "` | " + def + " | " + range + " | " + help + " |");
  }
  std::vector<std::string> prefix_;
};

void print_fields(const Params& params) {
  FieldTable table;
  params.inspect(table);
  if (table.rows.empty()) {
    std::printf("No parameters.\n\n");
    return;
  }
  std::printf("| key | default | range | meaning |\n|---|---|---|---|\n");
  for (const std::string& row : table.rows) std::printf("%s\n", row.c_str());
  std::printf("\n");
}

}  // namespace

namespace {

bool load_plugins(const std::vector<std::string>& plugins, const char* command) {
  for (const std::string& p : plugins) {
    try {
      scenario::load_plugin(std::filesystem::canonical(p).string());
    } catch (const std::exception& e) {
      std::fprintf(stderr, "formation %s: %s\n", command, e.what());
      return false;
    }
  }
  return true;
}

}  // namespace

int run_schema(const std::vector<std::string>& plugins) {
  if (!load_plugins(plugins, "schema")) return kExitBadInput;
  std::fputs(scenario::scenario_schema().c_str(), stdout);
  return kExitOk;
}

int run_catalog(const std::vector<std::string>& plugins) {
  if (!load_plugins(plugins, "catalog")) return kExitBadInput;
  for (const PlantKind& k : plant_kinds()) {
    std::printf("#### plant `%s`\n\n%s\n\n", k.name.c_str(), k.summary.c_str());
    print_fields(k.defaults);
  }
  for (const TrackerKind& k : tracker_kinds()) {
    std::string plants;
    for (const std::string& p : k.plants) plants += (plants.empty() ? "" : ", ") + p;
    std::printf("#### tracker `%s` (plants: %s)\n\n%s\n\n", k.name.c_str(), plants.c_str(),
                k.summary.c_str());
    print_fields(k.defaults);
  }
  for (const TrajectoryKind& k : trajectory_kinds()) {
    std::printf("#### trajectory `%s`\n\n%s\n\n", k.name.c_str(), k.summary.c_str());
    print_fields(k.defaults);
  }
  for (const ShapeKind& k : shape_kinds()) {
    std::printf("#### shape `%s`\n\n%s\n\n", k.name.c_str(), k.summary.c_str());
    print_fields(k.defaults);
  }
  for (const ConsensusLawKind& k : consensus_law_kinds()) {
    std::string orders;
    for (ConsensusOrder o : k.orders)
      orders += std::string(orders.empty() ? "" : ", ") + consensus_order_name(o);
    std::printf("#### consensus law `%s` (orders: %s)\n\n%s\n\n", k.name.c_str(), orders.c_str(),
                k.summary.c_str());
    print_fields(k.defaults);
  }
  return kExitOk;
}

int run_compare_plot(const std::string& compare_dir) {
  return run_python_tool("plot_compare.py", {compare_dir}, "compare");
}

}  // namespace formation::cli

// Throughput of the in-process simulator, in agent-steps per second (robots x Simulator::step
// calls). Target: >= 1e6 agent-steps/s for single integrators at N = 100 on one core.
// bm_link_steps: the links' share, in link-steps per second (neighbour links x steps) and the
// bytes each link owns, on ring and complete graphs (docs/performance.md "Link runtime memory").
//
// Each benchmark iteration is one Simulator::step(). The simulator is rebuilt (timing paused)
// whenever its run is done; a run is kStepsPerRun steps, so the pause costs well under 0.1 %.

#include <benchmark/benchmark.h>

#include <cmath>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "core/metrics/metrics.hpp"
#include "core/sim/simulator.hpp"
#include "scenario/build.hpp"
#include "scenario/scenario.hpp"

namespace {

namespace sc = formation::scenario;

constexpr double kDtS = 0.01;
constexpr long kStepsPerRun = 10000;  // 100 s at dt = 0.01 s

enum class PlantCase { kSingleIntegrator, kDynamicWmr };

enum class Graph { kRing, kComplete };

/// Ring (or complete) graph, polygon formation, robots on a circle, leader on the seed 000
/// circle. dt_s: a complete graph of n robots needs dt (n + kp) < 2 for its Euler-like steps.
/// network: extra `network:` keys ("" for perfect links).
std::string scenario_yaml(PlantCase plant, int n, Graph graph = Graph::kRing, double dt_s = kDtS,
                          const std::string& network = "") {
  std::string robots;
  std::string consensus;
  if (plant == PlantCase::kSingleIntegrator) {
    robots = "  plant: {model: single_integrator}\n  tracker: direct\n";
    consensus = "consensus: {order: single, kp: 1.0}\n";
  } else {
    robots = "  plant: {model: dynamic_wmr}\n  tracker: dynamic_fl\n";
    consensus = "consensus: {order: double, kp: 1.0, kv: 2.0}\n";
  }
  return "name: bench\n"
         "time: {dt_s: " +
         std::to_string(dt_s) + ", duration_s: " + std::to_string(dt_s * kStepsPerRun) +
         ", substeps: 1}\n"
         "robots:\n"
         "  count: " +
         std::to_string(n) + "\n" + robots +
         "  initial: {layout: circle, radius_m: 2.0, centre_m: [0.5, 3.5]}\n"
         "graph: {topology: " +
         std::string(graph == Graph::kRing ? "ring" : "complete") +
         "}\n"
         "formation: {shape: polygon, radius_m: 1.0}\n"
         "leader: {trajectory: circle, centre_m: [0.0, 0.0], radius_m: 3.0,"
         " rate_radps: -0.5235987755982988, phase_rad: 1.5707963267948966}\n" +
         consensus + (network.empty() ? "" : "network: {" + network + "}\n");
}

/// Everything one timed run needs; rebuilt when the simulator is done.
struct Run {
  explicit Run(const sc::Scenario& scenario, bool with_metrics)
      : sim(sc::make_sim_setup(scenario)) {
    if (with_metrics) {
      accumulator =
          std::make_unique<formation::MetricsAccumulator>(scenario.dt_s, sim.robot_count());
      inputs.resize(static_cast<std::size_t>(sim.robot_count()));
    }
  }
  formation::Simulator sim;
  std::unique_ptr<formation::MetricsAccumulator> accumulator;
  std::vector<formation::PlantInput> inputs;
};

/// args: robot count. with_metrics: also feed every step into a MetricsAccumulator, as
/// io::RunRecorder does (the per-step StepMetrics are computed inside step() either way).
void bm_sim_step(benchmark::State& state, PlantCase plant, bool with_metrics) {
  const int n = static_cast<int>(state.range(0));
  const sc::Scenario scenario = sc::parse_scenario(scenario_yaml(plant, n), "bench.yaml");
  auto run = std::make_unique<Run>(scenario, with_metrics);
  long runs = 1;

  for (auto _ : state) {
    if (run->sim.done()) {
      state.PauseTiming();
      run = std::make_unique<Run>(scenario, with_metrics);
      ++runs;
      state.ResumeTiming();
    }
    const formation::StepRecord& record = run->sim.step();
    if (with_metrics) {
      for (std::size_t i = 0; i < record.robots.size(); ++i)
        run->inputs[i] = record.robots[i].input;
      run->accumulator->add(record.t_s, record.metrics,
                            std::span<const formation::PlantInput>(run->inputs));
    }
    benchmark::DoNotOptimize(&record);
  }

  // A diverging closed loop would time NaN arithmetic, not the simulator.
  const formation::StepRecord& last = run->sim.final_record();
  if (!std::isfinite(last.metrics.tracking_rms_m) || last.metrics.tracking_rms_m > 10.0) {
    state.SkipWithError("closed loop diverged; the timing is meaningless");
    return;
  }
  const auto agent_steps = static_cast<double>(state.iterations()) * n;
  state.SetItemsProcessed(static_cast<std::int64_t>(agent_steps));
  state.counters["agent_steps_per_s"] =
      benchmark::Counter(agent_steps, benchmark::Counter::kIsRate);
  state.counters["runs"] = static_cast<double>(runs);
}

/// The links' cost: single integrators (the cheapest plant and controller) on a ring or complete
/// graph, perfect or faulty links. Counters: link_steps_per_s (neighbour links x steps per
/// second), bytes_per_link (StepLink::memory_bytes of a neighbour link, mean) and
/// runtime_bytes_per_link (AgentRuntime::link_memory_bytes over the neighbour links: also the
/// neighbour lists, weights, consensus-term scratch and each agent's leader and plant links).
void bm_link_steps(benchmark::State& state, Graph graph, bool faulty) {
  const int n = static_cast<int>(state.range(0));
  const double dt_s = graph == Graph::kComplete ? 0.001 : kDtS;
  // 5-9 ms of delay (5-9 steps in flight) and 10 % loss on every neighbour link.
  const std::string network = faulty ? "applies_to: [neighbour], delay_s: 0.005, jitter: uniform, "
                                       "jitter_s: 0.004, loss: bernoulli, loss_p: 0.1"
                                     : "";
  const sc::Scenario scenario = sc::parse_scenario(
      scenario_yaml(PlantCase::kSingleIntegrator, n, graph, dt_s, network), "bench.yaml");
  auto sim = std::make_unique<formation::Simulator>(sc::make_sim_setup(scenario));
  double links = 0.0;
  for (int i = 0; i < n; ++i) {
    links += static_cast<double>(sim->agent_runtime(i).in_neighbours().size());
  }

  for (auto _ : state) {
    if (sim->done()) {
      state.PauseTiming();
      sim = std::make_unique<formation::Simulator>(sc::make_sim_setup(scenario));
      state.ResumeTiming();
    }
    benchmark::DoNotOptimize(&sim->step());
  }

  const formation::StepRecord& last = sim->final_record();
  if (!std::isfinite(last.metrics.tracking_rms_m) || last.metrics.tracking_rms_m > 10.0) {
    state.SkipWithError("closed loop diverged; the timing is meaningless");
    return;
  }
  double link_bytes = 0.0;
  double runtime_bytes = 0.0;
  for (int i = 0; i < n; ++i) {
    const formation::AgentRuntime& a = sim->agent_runtime(i);
    for (std::size_t k = 0; k < a.in_neighbours().size(); ++k) {
      link_bytes += static_cast<double>(a.neighbour_link(k).memory_bytes());
    }
    runtime_bytes += static_cast<double>(a.link_memory_bytes());
  }
  const double link_steps = static_cast<double>(state.iterations()) * links;
  state.SetItemsProcessed(static_cast<std::int64_t>(link_steps));
  state.counters["links"] = links;
  state.counters["link_steps_per_s"] = benchmark::Counter(link_steps, benchmark::Counter::kIsRate);
  state.counters["bytes_per_link"] = link_bytes / links;
  state.counters["runtime_bytes_per_link"] = runtime_bytes / links;
}

/// compute_step_metrics alone (called by every Simulator::step), to show its share.
void bm_step_metrics(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const sc::Scenario scenario =
      sc::parse_scenario(scenario_yaml(PlantCase::kSingleIntegrator, n), "bench.yaml");
  formation::Simulator sim(sc::make_sim_setup(scenario));
  const formation::StepRecord& record = sim.step();
  std::vector<formation::Vec2> positions;
  std::vector<formation::Vec2> desired;
  for (const formation::RobotRecord& r : record.robots) {
    positions.push_back(r.output.position);
    desired.push_back(r.shared.desired.p);
  }
  const auto edges = formation::graph_edges(scenario.adjacency);
  for (auto _ : state) {
    benchmark::DoNotOptimize(positions.data());
    formation::StepMetrics m = formation::compute_step_metrics(positions, desired, edges);
    benchmark::DoNotOptimize(m);
  }
  const auto agent_steps = static_cast<double>(state.iterations()) * n;
  state.SetItemsProcessed(static_cast<std::int64_t>(agent_steps));
  state.counters["agent_steps_per_s"] =
      benchmark::Counter(agent_steps, benchmark::Counter::kIsRate);
}

}  // namespace

BENCHMARK_CAPTURE(bm_sim_step, single_integrator, PlantCase::kSingleIntegrator, false)
    ->ArgName("N")
    ->Arg(4)
    ->Arg(20)
    ->Arg(100);
BENCHMARK_CAPTURE(bm_sim_step, single_integrator_metrics, PlantCase::kSingleIntegrator, true)
    ->ArgName("N")
    ->Arg(4)
    ->Arg(20)
    ->Arg(100);
BENCHMARK_CAPTURE(bm_sim_step, dynamic_wmr, PlantCase::kDynamicWmr, false)
    ->ArgName("N")
    ->Arg(4)
    ->Arg(20)
    ->Arg(100);
BENCHMARK_CAPTURE(bm_sim_step, dynamic_wmr_metrics, PlantCase::kDynamicWmr, true)
    ->ArgName("N")
    ->Arg(4)
    ->Arg(20)
    ->Arg(100);
BENCHMARK(bm_step_metrics)->ArgName("N")->Arg(4)->Arg(20)->Arg(100);
BENCHMARK_CAPTURE(bm_link_steps, ring, Graph::kRing, false)->ArgName("N")->Arg(100)->Arg(1000);
BENCHMARK_CAPTURE(bm_link_steps, complete, Graph::kComplete, false)
    ->ArgName("N")
    ->Arg(100)
    ->Arg(300);
BENCHMARK_CAPTURE(bm_link_steps, complete_faulty, Graph::kComplete, true)->ArgName("N")->Arg(100);

BENCHMARK_MAIN();

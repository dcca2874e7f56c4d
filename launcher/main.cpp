// formation: run, simulate, validate and inspect multi-robot formation experiments.

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "dds/security.hpp"
#include "launcher/commands.hpp"
#include "launcher/compare.hpp"
#include "launcher/fault.hpp"
#include "launcher/join.hpp"
#include "launcher/run.hpp"
#include "launcher/sweep.hpp"
#include "launcher/view.hpp"

int main(int argc, char** argv) {
  namespace cli = formation::cli;
  std::string command_line;
  for (int i = 0; i < argc; ++i) command_line += (i ? " " : "") + std::string(argv[i]);

  CLI::App app{"formation: multi-robot formation tracking experiments over a (simulated) network"};
  app.set_version_flag("--version", std::string("formation ") + FORMATION_VERSION);
  app.require_subcommand(1);

  cli::SimOptions sim;
  auto* sim_cmd = app.add_subcommand(
      "sim", "Run the whole experiment in one process and write a run directory");
  sim_cmd->add_option("scenario", sim.scenario, "Scenario YAML file")
      ->required()
      ->check(CLI::ExistingFile);
  sim_cmd->add_option("--out", sim.out,
                      "Run directory to write (default: <output.dir>/<name>-<utc>)");
  sim_cmd->add_option("--set", sim.overrides,
                      "Override a scenario key: key.path=value (repeatable)");
  sim_cmd->add_flag("--quiet", sim.quiet, "No progress lines and no summary on the terminal");
  sim_cmd->add_flag("--plot", sim.plot, "Write the plots into <run>/plots when done");

  cli::RunOptions run;
  auto* run_cmd = app.add_subcommand("run",
                                     "Launch the distributed system: one process per plant and "
                                     "agent, a leader and a monitor over DDS");
  run_cmd->add_option("scenario", run.scenario, "Scenario YAML file")
      ->required()
      ->check(CLI::ExistingFile);
  run_cmd->add_option("--out", run.out,
                      "Run directory to write (default: <output.dir>/<name>-<utc>)");
  run_cmd
      ->add_option("--mode", run.mode, "lockstep (deterministic, default) | realtime (wall clock)")
      ->check(CLI::IsMember({"lockstep", "realtime"}));
  run_cmd
      ->add_option("--transport", run.transport,
                   "shm (default) | udp (loopback only; a scenario with hosts: each host's "
                   "address, the default then) | lan (needs --interface)")
      ->check(CLI::IsMember({"shm", "udp", "lan"}));
  run_cmd
      ->add_option("--delivery", run.delivery,
                   "Lockstep only: best-effort (default: a lost sample is asked for again by "
                   "step, docs/lockstep-protocol.md) | reliable (Fast DDS repairs losses with "
                   "heartbeats and acknowledgements; about 1.6x slower)")
      ->check(CLI::IsMember({"best-effort", "reliable"}));
  run_cmd->add_option("--interface", run.interface,
                      "lan transport: address of the interface to use");
  run_cmd->add_option("--domain", run.domain, "DDS domain id 0-232 (default: random)")
      ->check(CLI::Range(0, 232));
  run_cmd->add_option("--set", run.overrides,
                      "Override a scenario key: key.path=value (repeatable)");
  run_cmd
      ->add_option("--discovery", run.discovery,
                   "shm/udp: simple (each process announces itself to the processes it shares a "
                   "topic with) | server (a "
                   "Fast DDS discovery server in the launcher) | auto (server from " +
                       std::to_string(cli::kServerFromRobots) + " robots, the default)")
      ->check(CLI::IsMember({"auto", "simple", "server"}));
  run_cmd->add_flag("--quiet", run.quiet, "No progress lines and no summary on the terminal");
  run_cmd->add_flag("--plot", run.plot, "Write the plots into <run>/plots when done");
  run_cmd
      ->add_option("--match-timeout", run.match_timeout_s,
                   "Seconds to wait until every process has matched its peers")
      ->check(CLI::PositiveNumber);
  run_cmd
      ->add_option("--step-timeout", run.step_timeout_s,
                   "Lockstep: seconds a process waits for one step's inputs")
      ->check(CLI::PositiveNumber);
  run_cmd->add_flag("--view", run.view,
                    "Serve the live view (docs/view.md) while the run goes: robots, links, errors "
                    "and fault controls in the browser, at http://127.0.0.1:8080/");
  run_cmd
      ->add_option("--view-port", run.view_port,
                   "The live view's port (default 8080; 0: any free one, the monitor prints it)")
      ->check(CLI::Range(0, 65535));
  run_cmd->add_option("--view-address", run.view_address,
                      "The live view's address (default 127.0.0.1; another one needs "
                      "--view-allow-remote)");
  run_cmd->add_flag("--view-allow-remote", run.view_allow_remote,
                    "Let the live view listen on a non-loopback address: anyone who reaches it "
                    "can break the run's network (the page has no login)");
  run_cmd->add_option(
      "--test-drop", run.test_drops,
      "Test only (lockstep): TOPIC:STEP, the sample of that step on that data topic (a batch "
      "topic: the batch starting there) is lost on the wire once, e.g. "
      "formation/robot2/agent_state:50; the protocol must recover it (repeatable)");

  cli::JoinOptions join;
  auto* join_cmd = app.add_subcommand(
      "join",
      "This host's part of a run on several hosts (scenario hosts): meet the launcher, measure "
      "this host's clock offset to it, run the processes placed here, send their files back");
  join_cmd->add_option("--launcher", join.launcher, "The launcher host's address (as in hosts)")
      ->required();
  join_cmd->add_option("--address", join.address, "This host's address (as in hosts)")->required();
  join_cmd->add_option("--domain", join.domain, "The run's DDS domain id (formation run prints it)")
      ->required()
      ->check(CLI::Range(0, 232));
  join_cmd->add_option("--out", join.out,
                       "Where this host's part of the run directory goes (default: runs)");
  join_cmd
      ->add_option("--timeout", join.timeout_s, "Seconds to wait for the launcher (default 300)")
      ->check(CLI::PositiveNumber);
  join_cmd->add_flag("--discovery-server", join.server,
                     "The run discovers through the launcher's discovery server (formation run "
                     "--discovery server; the printed join command says so)");
  join_cmd->add_flag("--quiet", join.quiet, "No progress lines");

  cli::SweepOptions sweep;
  bool sweep_no_plot = false;
  auto* sweep_cmd = app.add_subcommand(
      "sweep",
      "Run a scenario over a grid of parameter values and seeds; write sweep.csv and a plot");
  sweep_cmd->add_option("scenario", sweep.scenario, "Scenario YAML file")
      ->required()
      ->check(CLI::ExistingFile);
  sweep_cmd
      ->add_option("--vary", sweep.vary,
                   "key=start:step:stop (inclusive) or key=v1,v2,... (repeatable: a grid)")
      ->required();
  sweep_cmd
      ->add_option("--seeds", sweep.seeds,
                   "Seeds per grid point: the scenario's seed, seed + 1, ...")
      ->check(CLI::Range(1, 100000));
  sweep_cmd->add_option("--jobs", sweep.jobs, "Points run at once")->check(CLI::Range(1, 64));
  sweep_cmd
      ->add_option("--engine", sweep.engine,
                   "sim (in-process, default) | run (distributed lockstep processes)")
      ->check(CLI::IsMember({"sim", "run"}));
  sweep_cmd->add_option("--out", sweep.out,
                        "Sweep directory (default <output.dir>/sweep-<name>-<utc>); an "
                        "existing one is resumed: finished points are not rerun");
  sweep_cmd->add_option("--set", sweep.overrides,
                        "Override a scenario key for every point (repeatable)");
  sweep_cmd->add_option(
      "--metric", sweep.metric,
      "sweep.csv column to plot against the first varied key (e.g. formation_growth_rate)");
  sweep_cmd
      ->add_option("--domain-base", sweep.domain_base,
                   "engine run: first DDS domain id (one per job)")
      ->check(CLI::Range(0, 232));
  sweep_cmd->add_flag("--keep-runs", sweep.keep_runs,
                      "engine run: keep every point's run directory");
  sweep_cmd->add_option("--shard", sweep.shard,
                        "i/n: run only every n-th point, from the i-th (1 <= i <= n), for one job "
                        "of a cluster array; writes the points, not sweep.csv");
  sweep_cmd->add_option("--merge", sweep.merge,
                        "A shard's sweep directory whose points count as done (repeatable); "
                        "then no point is run here and a missing one is an error");
  sweep_cmd->add_flag("--no-plot", sweep_no_plot, "Do not write plots/sweep.png");
  sweep_cmd->add_flag("--quiet", sweep.quiet, "No progress bar and no summary");

  cli::FaultOptions fault;
  auto* fault_cmd = app.add_subcommand(
      "fault",
      "Inject a link fault into a running `formation run` (applied from the agents' next step)");
  fault_cmd->add_option("--domain", fault.domain, "DDS domain id of the run")
      ->required()
      ->check(CLI::Range(0, 232));
  fault_cmd->add_option(
      "--run-id", fault.run_id,
      "The run's id (printed by `formation run`, in its summary.json); default: the one run "
      "found on the domain");
  fault_cmd
      ->add_option("--transport", fault.transport,
                   "Transport of the run: shm | udp | lan (needs --interface); a run on several "
                   "hosts: give --launcher and --address instead")
      ->check(CLI::IsMember({"shm", "udp", "lan"}));
  fault_cmd->add_option("--interface", fault.interface, "lan: address of the interface to use");
  fault_cmd->add_flag("--discovery-server", fault.server,
                      "With --launcher: the run discovers through the launcher's discovery server");
  fault_cmd->add_option("--launcher", fault.launcher,
                        "A run on several hosts: the launcher host's address (its hosts entry)");
  fault_cmd->add_option("--address", fault.address,
                        "A run on several hosts: this host's address (its hosts entry)");
  fault_cmd
      ->add_option("--naming", fault.naming,
                   "The run's dds.naming: formation (default) | ros2 (a run on several hosts: "
                   "read from its scenario)")
      ->check(CLI::IsMember({"formation", "ros2"}));
  fault_cmd->add_option("--link", fault.link,
                        "FROM-TO: the neighbour link FROM -> TO (robot indices), or all");
  fault_cmd
      ->add_option("--kind", fault.kind,
                   "Link kind: neighbour (default) | leader | plant | command (use --link all or "
                   "--link R-R for robot R)")
      ->check(CLI::IsMember({"neighbour", "leader", "plant", "command"}));
  fault_cmd->add_option("--drop", fault.drop, "Bernoulli loss probability")
      ->check(CLI::Range(0.0, 1.0));
  fault_cmd->add_option("--delay", fault.delay_s, "Constant delay (s)")
      ->check(CLI::NonNegativeNumber);
  fault_cmd->add_option("--jitter", fault.jitter_s, "Uniform jitter width on top of the delay (s)")
      ->check(CLI::NonNegativeNumber);
  fault_cmd->add_flag("--down", fault.down, "Take the link down (until --up or --clear)");
  fault_cmd->add_flag("--up", fault.up, "Bring the link back up");
  fault_cmd->add_flag("--clear", fault.clear,
                      "Make the link perfect again (then apply the other options)");
  fault_cmd->add_option("--timeout", fault.timeout_s, "Seconds to wait for the run's processes")
      ->check(CLI::PositiveNumber);
  fault_cmd
      ->add_option("--security", fault.security_dir,
                   "A secured run's directory from formation certs (identity formation-fault)")
      ->check(CLI::ExistingDirectory);

  std::string certs_dir;
  int certs_robots = 0;
  auto* certs_cmd = app.add_subcommand(
      "certs",
      "Make a DDS Security directory: a CA, one identity per process of runs of up to N robots, "
      "signed governance and permissions (openssl); scenarios use it with security: {enabled: "
      "true, dir: DIR}");
  certs_cmd->add_option("dir", certs_dir, "Directory to create (must not hold a CA yet)")
      ->required();
  certs_cmd->add_option("--robots", certs_robots, "Largest robot count of the runs it serves")
      ->required()
      ->check(CLI::Range(1, 1000));

  cli::CompareOptions compare;
  bool compare_no_plot = false;
  auto* compare_cmd = app.add_subcommand(
      "compare",
      "Run every scenario in a directory (formation sim) and print one table: tracker, "
      "formation/tracking error, IAE, ISE, ITAE, control effort, chattering");
  compare_cmd->add_option("dir", compare.dir, "Directory of *.yaml scenarios, e.g. configs/compare")
      ->required()
      ->check(CLI::ExistingDirectory);
  compare_cmd->add_option("--set", compare.overrides,
                          "Override a scenario key in every scenario (repeatable)");
  compare_cmd->add_option("--out", compare.out,
                          "Output directory (default <output.dir>/compare-<utc>); "
                          "gets compare.md, compare.csv, runs/<scenario>/");
  compare_cmd->add_flag("--no-plot", compare_no_plot, "Do not write plots/compare.png");
  compare_cmd->add_flag("--quiet", compare.quiet, "No progress lines");

  // catalog and schema: --plugin loads a plugin first, so that its kinds are listed too.
  std::vector<std::string> plugins;
  const auto add_plugin_option = [&plugins](CLI::App* cmd) {
    cmd->add_option("--plugin", plugins,
                    "Also load this plugin (a shared library, core/plugin.hpp) and include its "
                    "kinds (repeatable)")
        ->check(CLI::ExistingFile);
  };
  auto* catalog_cmd = app.add_subcommand(
      "catalog",
      "Print every plant, tracker, trajectory, consensus-law and shape kind with its parameters "
      "(markdown): the built-in ones, then those of --plugin");
  add_plugin_option(catalog_cmd);
  auto* schema_cmd = app.add_subcommand(
      "schema",
      "Print the JSON Schema (draft 2020-12) of a scenario file, every kind's keys included, "
      "for editors to complete and check scenarios");
  add_plugin_option(schema_cmd);

  std::string validate_file;
  std::vector<std::string> validate_set;
  bool print_resolved = false;
  auto* validate_cmd =
      app.add_subcommand("validate", "Check a scenario file; exit 2 if it is invalid");
  validate_cmd->add_option("scenario", validate_file, "Scenario YAML file")
      ->required()
      ->check(CLI::ExistingFile);
  validate_cmd->add_option("--set", validate_set,
                           "Override a scenario key: key.path=value (repeatable)");
  validate_cmd->add_flag("--print", print_resolved,
                         "Print the resolved scenario (all defaults filled in)");

  std::string graph_file;
  std::vector<std::string> graph_set;
  auto* graph_cmd = app.add_subcommand(
      "graph", "Print the scenario's adjacency, Laplacian, eigenvalues and delay margins");
  graph_cmd->add_option("scenario", graph_file, "Scenario YAML file")
      ->required()
      ->check(CLI::ExistingFile);
  graph_cmd->add_option("--set", graph_set, "Override a scenario key: key.path=value (repeatable)");

  std::string plot_dir;
  int snapshots = 5;
  auto* plot_cmd =
      app.add_subcommand("plot", "Write PNG plots of a run directory into RUN_DIR/plots");
  plot_cmd->add_option("run_dir", plot_dir, "Run directory written by formation sim")->required();
  plot_cmd->add_option("--snapshots", snapshots, "Formation snapshots drawn on the XY plot")
      ->check(CLI::Range(0, 100));

  cli::ViewOptions view;
  auto* view_cmd = app.add_subcommand(
      "view",
      "Replay a finished run directory in the browser (the live view's page, docs/view.md): "
      "robots, links, errors, with a time slider and speed control. For a live run: formation "
      "run --view");
  view_cmd->add_option("run_dir", view.run_dir, "Run directory (formation run or formation sim)")
      ->required()
      ->check(CLI::ExistingDirectory);
  view_cmd->add_option("--port", view.port, "Port (default 8080; 0: any free one, printed)")
      ->check(CLI::Range(0, 65535));
  view_cmd->add_option("--address", view.address,
                       "Address to listen on (default 127.0.0.1; another one needs "
                       "--allow-remote)");
  view_cmd->add_flag("--allow-remote", view.allow_remote,
                     "Listen on a non-loopback address (anyone who reaches it sees the run)");
  view_cmd
      ->add_option("--max-frames", view.max_frames,
                   "Frames at most: the rows of states.csv are thinned to these (default "
                   "2000)")
      ->check(CLI::Range(2, 1000000));

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : cli::kExitBadInput;
  }

  sim.command_line = command_line;
  run.command_line = command_line;
  if (*sim_cmd) return cli::run_sim(sim);
  if (*view_cmd) {
    try {
      return cli::run_view(view);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "formation view: %s\n", e.what());
      return cli::kExitFailure;
    }
  }
  if (*fault_cmd) {
    try {
      return cli::run_fault(fault);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "formation fault: %s\n", e.what());
      return cli::kExitFailure;
    }
  }
  if (*certs_cmd) {
    try {
      const auto t0 = std::chrono::steady_clock::now();
      formation::dds::make_security_dir(certs_dir, certs_robots);
      std::printf("security directory   %s (%zu identities, %.1f s)\n", certs_dir.c_str(),
                  formation::dds::security_identities(certs_robots).size(),
                  std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      std::printf("keep %s/ca.key.pem off the robots: it signs new identities\n",
                  certs_dir.c_str());
      return cli::kExitOk;
    } catch (const std::invalid_argument& e) {
      std::fprintf(stderr, "%s\n", e.what());
      return cli::kExitBadInput;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "formation certs: %s\n", e.what());
      return cli::kExitFailure;
    }
  }
  if (*catalog_cmd) return cli::run_catalog(plugins);
  if (*schema_cmd) return cli::run_schema(plugins);
  if (*compare_cmd) {
    compare.plot = !compare_no_plot;
    compare.command_line = command_line;
    return cli::run_compare(compare);
  }
  if (*sweep_cmd) {
    sweep.plot = !sweep_no_plot;
    try {
      return cli::run_sweep(sweep);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "formation sweep: %s\n", e.what());
      return cli::kExitFailure;
    }
  }
  if (*run_cmd) {
    if (run_cmd->count("--delivery") > 0 && run.mode != "lockstep") {
      std::fprintf(stderr,
                   "formation run: --delivery is for lockstep (realtime data is always best "
                   "effort, keep-last 1)\n");
      return cli::kExitBadInput;
    }
    try {
      return cli::run_distributed(run);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "formation run: %s\n", e.what());
      return cli::kExitFailure;
    }
  }
  if (*join_cmd) {
    try {
      return cli::run_join(join);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "formation join: %s\n", e.what());
      return cli::kExitFailure;
    }
  }
  if (*validate_cmd) return cli::run_validate(validate_file, validate_set, print_resolved);
  if (*graph_cmd) return cli::run_graph(graph_file, graph_set);
  if (*plot_cmd) return cli::run_plot(plot_dir, snapshots);
  return cli::kExitBadInput;
}

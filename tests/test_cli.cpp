// Smoke and behaviour tests of the `formation` executable: help, validate, scenario errors
// (exit 2, file:line and key path, no run directory), the run directory written by `sim`,
// determinism, --set, memory (a million links; refusing what cannot fit), `graph` and `plot`.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

const fs::path kSourceDir = FORMATION_SOURCE_DIR;
const fs::path kFormation = fs::path(FORMATION_BIN_DIR) / "formation";
const fs::path kTriangleLine = kSourceDir / "configs" / "seed000_triangle_line.yaml";

constexpr const char* kStatesHeader =
    "step,t_s,robot,x_m,y_m,theta_rad,vx_mps,vy_mps,xd_m,yd_m,ux,uy,in0,in1";

struct Result {
  int exit_code = -1;
  std::string out;
  std::string err;
};

std::string quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += (c == '\'') ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

void write_text(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

nlohmann::json read_json(const fs::path& p) { return nlohmann::json::parse(read_text(p)); }

/// Replaces the first occurrence of `from` (which must exist) by `to`.
std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << "'" << from << "' not in the config";
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

class FormationCli : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/formation_test_cli_XXXXXX";
    ASSERT_NE(mkdtemp(tmpl), nullptr);
    tmp_ = tmpl;
  }
  void TearDown() override {
    std::error_code ec;
    if (!tmp_.empty()) fs::remove_all(tmp_, ec);
  }

  /// Runs formation with args from the source directory; stdout and stderr go to files.
  Result run(const std::vector<std::string>& args) {
    const fs::path out = tmp_ / ("out" + std::to_string(calls_) + ".txt");
    const fs::path err = tmp_ / ("err" + std::to_string(calls_) + ".txt");
    ++calls_;
    std::string cmd = "cd ";
    cmd += quote(kSourceDir.string());
    cmd += " && ";
    cmd += quote(kFormation.string());
    for (const auto& a : args) {
      cmd += ' ';
      cmd += quote(a);
    }
    cmd += " >";
    cmd += quote(out.string());
    cmd += " 2>";
    cmd += quote(err.string());
    const int status = std::system(cmd.c_str());
    Result r;
    r.exit_code = (status != -1 && WIFEXITED(status)) ? WEXITSTATUS(status) : -1;
    r.out = read_text(out);
    r.err = read_text(err);
    return r;
  }

  /// `formation sim <scenario> --out <dir> --quiet [extra...]`, expected to succeed.
  fs::path sim(const fs::path& scenario, const std::string& name,
               const std::vector<std::string>& extra = {}) {
    const fs::path dir = tmp_ / name;
    std::vector<std::string> args = {"sim", scenario.string(), "--out", dir.string(), "--quiet"};
    args.insert(args.end(), extra.begin(), extra.end());
    const Result r = run(args);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return dir;
  }

  /// Writes a copy of the triangle-line config with one text replacement.
  fs::path broken_config(const std::string& from, const std::string& to) {
    const fs::path p = tmp_ / "bad.yaml";
    write_text(p, replaced(read_text(kTriangleLine), from, to));
    return p;
  }

  /// Runs sim on a bad config and checks exit 2 and that nothing was written.
  Result expect_rejected(const fs::path& scenario, const std::vector<std::string>& extra = {}) {
    const fs::path out = tmp_ / "run";
    const fs::path base = tmp_ / "runs";
    std::vector<std::string> args = {"sim",
                                     scenario.string(),
                                     "--out",
                                     out.string(),
                                     "--quiet",
                                     "--set",
                                     "output.dir=" + base.string()};
    args.insert(args.end(), extra.begin(), extra.end());
    const Result r = run(args);
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_FALSE(fs::exists(out));
    EXPECT_FALSE(fs::exists(base));
    EXPECT_NE(r.err.find("formation: "), std::string::npos) << r.err;
    return r;
  }

  /// Runs formation with args from the source directory, output discarded; returns its exit
  /// code and sets its peak resident set size (KiB, from wait4).
  int run_measured(const std::vector<std::string>& args, long* max_rss_kib) {
    std::vector<std::string> argv_text = {kFormation.string()};
    argv_text.insert(argv_text.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (std::string& a : argv_text) argv.push_back(a.data());
    argv.push_back(nullptr);
    const pid_t pid = fork();
    if (pid == 0) {
      const int null = open("/dev/null", O_WRONLY);
      dup2(null, 1);
      dup2(null, 2);
      if (chdir(kSourceDir.c_str()) == 0) execv(argv[0], argv.data());
      _exit(127);
    }
    int status = 0;
    rusage usage{};
    if (pid < 0 || wait4(pid, &status, 0, &usage) != pid) return -1;
    *max_rss_kib = usage.ru_maxrss;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

  fs::path tmp_;
  int calls_ = 0;
};

void expect_contains(const std::string& text, const std::string& part) {
  EXPECT_NE(text.find(part), std::string::npos) << "expected '" << part << "' in:\n" << text;
}

// --- help -------------------------------------------------------------------------------------

TEST_F(FormationCli, HelpListsSubcommandsAndOptions) {
  const Result top = run({"--help"});
  EXPECT_EQ(top.exit_code, 0) << top.err;
  for (const char* s : {"sim", "validate", "graph", "plot", "--version"})
    expect_contains(top.out, s);

  const std::vector<std::pair<std::string, std::vector<std::string>>> commands = {
      {"sim", {"scenario", "--out", "--set", "--quiet", "--plot"}},
      {"validate", {"scenario", "--set", "--print"}},
      {"graph", {"scenario", "--set"}},
      {"plot", {"run_dir", "--snapshots"}},
  };
  for (const auto& [command, options] : commands) {
    SCOPED_TRACE(command);
    const Result r = run({command, "--help"});
    EXPECT_EQ(r.exit_code, 0) << r.err;
    for (const auto& o : options) expect_contains(r.out, o);
  }
}

TEST_F(FormationCli, BadCommandLineExitsTwo) {
  EXPECT_EQ(run({}).exit_code, 2);
  EXPECT_EQ(run({"simulate"}).exit_code, 2);
  EXPECT_EQ(run({"sim", (tmp_ / "missing.yaml").string()}).exit_code, 2);
  EXPECT_EQ(run({"plot", (tmp_ / "no_such_run").string()}).exit_code, 2);
}

// --- validate and scenario errors -------------------------------------------------------------

TEST_F(FormationCli, ValidateDefaultConfig) {
  const Result r = run({"validate", "configs/default.yaml"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  expect_contains(r.out, "configs/default.yaml: ok");
  expect_contains(r.out, "4 robots");
}

TEST_F(FormationCli, ValidateEveryConfig) {
  for (const auto& entry : fs::recursive_directory_iterator(kSourceDir / "configs")) {
    if (entry.path().extension() != ".yaml") continue;
    SCOPED_TRACE(entry.path().string());
    const Result r = run({"validate", entry.path().string()});
    EXPECT_EQ(r.exit_code, 0) << r.err;
  }
}

// configs/README.md documents every catalogue key: its section is `formation catalog`'s output
// (tools/update_catalog_doc.py rewrites it).
TEST_F(FormationCli, CatalogIsDocumented) {
  const Result r = run({"catalog"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* kind : {"plant `platform`", "tracker `adp_dob`", "tracker `pfsmc`",
                           "tracker `mrac`", "tracker `lqi`", "tracker `computed_torque`",
                           "tracker `fl_smc_nn`", "trajectory `programmed_motion`"}) {
    expect_contains(r.out, kind);
  }
  std::ifstream in(kSourceDir / "configs" / "README.md");
  const std::string readme((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string begin = "<!-- formation catalog: begin (tools/update_catalog_doc.py) -->\n";
  const std::size_t b = readme.find(begin);
  const std::size_t e = readme.find("<!-- formation catalog: end -->");
  ASSERT_NE(b, std::string::npos);
  ASSERT_NE(e, std::string::npos);
  EXPECT_EQ(readme.substr(b + begin.size(), e - b - begin.size()), r.out)
      << "run tools/update_catalog_doc.py build/bin/formation";
}

// `formation compare`: one table row per scenario, the same numbers as `formation sim` gives
// each of them, compare.csv beside it, and a clear exit 2 for a directory without scenarios.
TEST_F(FormationCli, CompareRunsEveryScenarioOfADirectory) {
  const fs::path dir = tmp_ / "cmp";
  fs::create_directories(dir);
  fs::copy_file(kSourceDir / "configs" / "compare" / "05_mrac.yaml", dir / "a_mrac.yaml");
  fs::copy_file(kSourceDir / "configs" / "compare" / "06_lqi.yaml", dir / "b_lqi.yaml");
  const Result r = run({"compare", dir.string(), "--set", "time.duration_s=2", "--out",
                        (tmp_ / "out").string(), "--no-plot", "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  expect_contains(r.out, "| a_mrac | mrac | dc_motor_wmr |");
  expect_contains(r.out, "| b_lqi | lqi | dc_motor_wmr |");
  const std::string csv = read_text(tmp_ / "out" / "compare.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 3);
  // The row's RMS formation error is the run's summary value.
  const nlohmann::json s = read_json(tmp_ / "out" / "runs" / "a_mrac" / "summary.json");
  char cell[32];
  std::snprintf(cell, sizeof cell, "%.4g", s["rms_formation_error"].get<double>());
  expect_contains(r.out, std::string("| a_mrac | mrac | dc_motor_wmr | ") + cell + " |");
  EXPECT_GT(s["rms_formation_error"].get<double>(), 0.01);
  // The catalogue's trackers that no scenario ran are named, in the table's file too.
  const std::string left_out = "Not compared here (no scenario runs them): direct, kinematic_fl,";
  expect_contains(r.out, left_out);
  expect_contains(read_text(tmp_ / "out" / "compare.md"), left_out);
  const std::string line = r.out.substr(r.out.find(left_out));
  EXPECT_EQ(line.find("mrac"), std::string::npos) << line;
  expect_contains(line, "roller_racer_pfl");

  fs::create_directories(tmp_ / "empty");
  const Result bad = run({"compare", (tmp_ / "empty").string()});
  EXPECT_EQ(bad.exit_code, 2);
  expect_contains(bad.err, "no *.yaml scenario files");

  // Every scenario is built before any runs: a factory's check fails the whole compare (exit 2).
  const Result unstable =
      run({"compare", dir.string(), "--set", "robots.tracker.k_ref_1ps=[3000, 3000]", "--out",
           (tmp_ / "out2").string(), "--quiet"});
  EXPECT_EQ(unstable.exit_code, 2);
  expect_contains(unstable.err, "k_ref_1ps * dt_s = 3");
  EXPECT_FALSE(fs::exists(tmp_ / "out2"));
  fs::copy_file(dir / "a_mrac.yaml", dir / "a_mrac.yml");
  const Result twice = run({"compare", dir.string(), "--quiet"});
  EXPECT_EQ(twice.exit_code, 2);
  expect_contains(twice.err, "two scenarios named a_mrac");
}

// A sweep spread over a cluster: three shards (as three array jobs would run them, each into
// its own directory) merged by a run that runs nothing give the single-machine sweep.csv and
// sweep.json byte for byte; a merge that lacks a shard, a bad shard and both options refuse.
TEST_F(FormationCli, ShardedSweepMergesToTheSingleMachineSweep) {
  const std::vector<std::string> sweep = {
      "sweep", "configs/delay_ring4.yaml", "--vary",   "network.delay_s=0:0.1:0.5", "--seeds", "2",
      "--set", "time.duration_s=5",        "--no-plot"};
  auto with = [&](std::vector<std::string> extra) {
    std::vector<std::string> a = sweep;
    a.insert(a.end(), extra.begin(), extra.end());
    return run(a);
  };
  const Result all = with({"--out", (tmp_ / "all").string()});
  ASSERT_EQ(all.exit_code, 0) << all.err;
  std::vector<std::string> merge = {"--out", (tmp_ / "merged").string()};
  for (int i = 1; i <= 3; ++i) {
    const fs::path dir = tmp_ / ("s" + std::to_string(i));
    const Result s = with({"--shard", std::to_string(i) + "/3", "--out", dir.string()});
    ASSERT_EQ(s.exit_code, 0) << s.err;
    expect_contains(s.out, "shard                " + std::to_string(i) + "/3: 4 of 12 points");
    EXPECT_FALSE(fs::exists(dir / "sweep.csv"));
    for (int p = 0; p < 12; ++p)  // points i - 1, i + 2, ...: its own only
      EXPECT_EQ(fs::exists(dir / "points" / (std::to_string(p) + ".json")), p % 3 == i - 1) << p;
    merge.push_back("--merge");
    merge.push_back(dir.string());
  }
  const Result merged = with(merge);
  ASSERT_EQ(merged.exit_code, 0) << merged.err;
  expect_contains(merged.out, "points               12 (0 run now, 12 resumed)");
  const std::string csv = read_text(tmp_ / "all" / "sweep.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 13);
  EXPECT_EQ(read_text(tmp_ / "merged" / "sweep.csv"), csv);
  EXPECT_EQ(read_text(tmp_ / "merged" / "sweep.json"), read_text(tmp_ / "all" / "sweep.json"));
  EXPECT_TRUE(fs::exists(tmp_ / "merged" / "points" / "11.json"));  // copied in

  const Result partial = with({"--out", (tmp_ / "partial").string(), "--merge",
                               (tmp_ / "s1").string(), "--merge", (tmp_ / "s3").string()});
  EXPECT_EQ(partial.exit_code, 2);
  expect_contains(partial.err,
                  "4 of 12 points are in none of the directories (points 1, 4, 7, 10;");
  EXPECT_FALSE(fs::exists(tmp_ / "partial" / "sweep.csv"));
  for (const std::string bad : {"0/3", "4/3", "3", "a/b", "1/0"}) {
    const Result r = with({"--shard", bad, "--out", (tmp_ / "bad").string()});
    EXPECT_EQ(r.exit_code, 2) << bad;
    expect_contains(r.err, "want i/n with 1 <= i <= n");
  }
  const Result both = with({"--shard", "1/2", "--merge", (tmp_ / "s1").string()});
  EXPECT_EQ(both.exit_code, 2);
  expect_contains(both.err, "not both");
}

// A misspelled key must be reported by its own (misspelled) name.
TEST_F(FormationCli, MisspelledKeyIsRejectedBeforeAnyOutput) {
  const fs::path bad = broken_config("duration_s: 20", "duraton_s: 20");
  const Result r = expect_rejected(bad);
  expect_contains(r.err, bad.string() + ":7:");
  expect_contains(r.err, "time.duraton_s");
}

TEST_F(FormationCli, MisspelledOptionalKeyIsRejectedBeforeAnyOutput) {
  const fs::path bad = broken_config("substeps: 1", "substep: 1");
  const Result r = expect_rejected(bad);
  expect_contains(r.err, bad.string() + ":7:");
  expect_contains(r.err, "time.substep");
  expect_contains(r.err, "did you mean 'substeps'");
}

TEST_F(FormationCli, WrongTypeIsRejected) {
  const fs::path bad = broken_config("dt_s: 0.01", "dt_s: fast");
  const Result r = expect_rejected(bad);
  expect_contains(r.err, bad.string() + ":7:");
  expect_contains(r.err, "time.dt_s");
  expect_contains(r.err, "expected a number");
}

TEST_F(FormationCli, OutOfRangeIsRejected) {
  const fs::path bad = broken_config("count: 3", "count: 0");
  const Result r = expect_rejected(bad);
  expect_contains(r.err, bad.string() + ":9:");
  expect_contains(r.err, "robots.count");
  expect_contains(r.err, "out of range");
}

TEST_F(FormationCli, MissingKeyIsRejected) {
  const fs::path bad = broken_config("graph: {topology: complete}", "graph: {directed: false}");
  const Result r = expect_rejected(bad);
  expect_contains(r.err, bad.string() + ":");
  expect_contains(r.err, "graph.topology");
  expect_contains(r.err, "required key is missing");
}

TEST_F(FormationCli, BadOverrideIsRejected) {
  const Result r = expect_rejected(kTriangleLine, {"--set", "robots.count=0"});
  expect_contains(r.err, "--set robots.count");
  expect_contains(r.err, "out of range");
  const Result malformed = expect_rejected(kTriangleLine, {"--set", "time.dt_s"});
  expect_contains(malformed.err, "--set time.dt_s");
}

// --- sim and the run directory ----------------------------------------------------------------

TEST_F(FormationCli, SimWritesRunDirectory) {
  const fs::path dir = sim(kTriangleLine, "r");
  constexpr long kSteps = 2000;  // 20 s / 0.01 s
  constexpr long kRobots = 3;

  EXPECT_TRUE(fs::is_directory(dir / "logs"));
  EXPECT_TRUE(fs::is_directory(dir / "plots"));
  ASSERT_TRUE(fs::exists(dir / "scenario.yaml"));
  expect_contains(read_text(dir / "scenario.yaml"), "name: seed000-triangle-line");

  ASSERT_TRUE(fs::exists(dir / "manifest.json"));
  const nlohmann::json manifest = read_json(dir / "manifest.json");
  EXPECT_EQ(manifest.at("seed"), 1);
  EXPECT_EQ(manifest.at("mode"), "sim");
  ASSERT_TRUE(manifest.at("git_commit").is_string());
  EXPECT_FALSE(manifest.at("git_commit").get<std::string>().empty());
  EXPECT_EQ(manifest.at("steps"), kSteps);
  ASSERT_TRUE(manifest.at("robots").is_array());
  ASSERT_EQ(manifest.at("robots").size(), static_cast<std::size_t>(kRobots));
  for (const auto& robot : manifest.at("robots")) EXPECT_EQ(robot.at("plant"), "unicycle");

  const std::vector<std::string> states = lines_of(read_text(dir / "states.csv"));
  ASSERT_FALSE(states.empty());
  EXPECT_EQ(states.front(), kStatesHeader);
  EXPECT_EQ(static_cast<long>(states.size()) - 1, (kSteps + 1) * kRobots);
  EXPECT_EQ(states.back().rfind("2000,20,2,", 0), 0u) << states.back();

  const std::vector<std::string> metrics = lines_of(read_text(dir / "metrics.csv"));
  ASSERT_FALSE(metrics.empty());
  EXPECT_EQ(metrics.front().rfind("step,t_s,", 0), 0u) << metrics.front();
  EXPECT_EQ(static_cast<long>(metrics.size()) - 1, kSteps + 1);

  const nlohmann::json summary = read_json(dir / "summary.json");
  for (const char* key : {"rms_formation_error", "max_formation_error", "final_formation_error",
                          "rms_tracking_error", "mse", "iae", "ise", "itae", "settling_time_s",
                          "control_effort", "steps", "sim_time_s", "wall_time_s"}) {
    EXPECT_TRUE(summary.contains(key)) << key;
  }
  EXPECT_EQ(summary.at("steps"), kSteps);
  EXPECT_DOUBLE_EQ(summary.at("sim_time_s").get<double>(), 20.0);
  EXPECT_LT(summary.at("final_formation_error").get<double>(), 1e-6);
  EXPECT_GE(summary.at("wall_time_s").get<double>(), 0.0);
}

TEST_F(FormationCli, SimIsDeterministic) {
  const fs::path a = sim(kTriangleLine, "a");
  const fs::path b = sim(kTriangleLine, "b");
  EXPECT_EQ(read_text(a / "states.csv"), read_text(b / "states.csv"));
  EXPECT_EQ(read_text(a / "metrics.csv"), read_text(b / "metrics.csv"));
  nlohmann::json sa = read_json(a / "summary.json");
  nlohmann::json sb = read_json(b / "summary.json");
  sa.erase("wall_time_s");
  sb.erase("wall_time_s");
  EXPECT_EQ(sa, sb);
  EXPECT_EQ(read_text(a / "scenario.yaml"), read_text(b / "scenario.yaml"));
}

TEST_F(FormationCli, SetOverrideAndResolvedScenarioReproduceTheRun) {
  const fs::path first = sim(kTriangleLine, "short", {"--set", "time.duration_s=2"});
  const nlohmann::json summary = read_json(first / "summary.json");
  EXPECT_EQ(summary.at("steps"), 200);
  EXPECT_DOUBLE_EQ(summary.at("sim_time_s").get<double>(), 2.0);
  const std::string states = read_text(first / "states.csv");
  EXPECT_EQ(static_cast<long>(lines_of(states).size()) - 1, 201 * 3);

  const fs::path again = sim(first / "scenario.yaml", "again");
  EXPECT_EQ(read_text(again / "states.csv"), states);
  EXPECT_EQ(read_text(again / "scenario.yaml"), read_text(first / "scenario.yaml"));

  // validate --print gives the same resolved text as the run directory holds.
  const Result printed =
      run({"validate", kTriangleLine.string(), "--print", "--set", "time.duration_s=2"});
  EXPECT_EQ(printed.exit_code, 0) << printed.err;
  EXPECT_EQ(printed.out, read_text(first / "scenario.yaml"));
}

TEST_F(FormationCli, OutOnAnExistingRunIsRefused) {
  const fs::path dir = sim(kTriangleLine, "r", {"--set", "time.duration_s=0.1"});
  const std::string states = read_text(dir / "states.csv");
  const Result r = run({"sim", kTriangleLine.string(), "--out", dir.string(), "--quiet"});
  EXPECT_EQ(r.exit_code, 2);
  expect_contains(r.err, dir.string());
  expect_contains(r.err, "already holds a run");
  EXPECT_EQ(read_text(dir / "states.csv"), states);
}

// --- memory: a million links, and a scenario that cannot fit -----------------------------------

/// --set overrides that make configs/default.yaml a 1000-robot complete graph (999000 links)
/// of single integrators on a circle, for `duration_s`; dt = 1 ms keeps dt (n + kp) < 2, the
/// loop stable.
std::vector<std::string> complete_graph_1000(const std::string& duration_s) {
  const std::vector<std::string> overrides = {
      "robots.count=1000",       "robots.plant={model: single_integrator}",
      "robots.tracker=direct",   "consensus={order: single, kp: 1.0}",
      "formation.shape=polygon", "robots.initial={layout: circle, radius_m: 20}",
      "formation.radius_m=10",   "graph.topology=complete",
      "time.dt_s=0.001",         "time.duration_s=" + duration_s};
  std::vector<std::string> args;
  for (const std::string& o : overrides) args.insert(args.end(), {"--set", o});
  return args;
}

const fs::path kDefault = kSourceDir / "configs" / "default.yaml";

TEST_F(FormationCli, SimOfA1000RobotCompleteGraphStaysUnderOneGibibyte) {
  const fs::path dir = tmp_ / "complete1000";
  std::vector<std::string> args = {"sim", kDefault.string(), "--out", dir.string(), "--quiet"};
  for (const std::string& a : complete_graph_1000("0.005")) args.push_back(a);
  long max_rss_kib = 0;
  ASSERT_EQ(run_measured(args, &max_rss_kib), 0);
  EXPECT_LT(max_rss_kib, 1024L * 1024) << "peak RSS " << max_rss_kib << " KiB";
  const nlohmann::json summary = read_json(dir / "summary.json");
  EXPECT_EQ(summary["steps"], 5);
  EXPECT_LT(summary["final_formation_error"].get<double>(),
            summary["max_formation_error"].get<double>());
  const std::string links = read_text(dir / "links.csv");
  EXPECT_EQ(std::count(links.begin(), links.end(), '\n'), 1 + 1000 * 999);  // header + every link
  EXPECT_EQ(read_json(dir / "manifest.json")["edges"].size(), 1000u * 999);
}

TEST_F(FormationCli, ScenarioThatDoesNotFitInMemoryIsRefusedBeforeAnyOutput) {
  // 100 s of delay at dt = 1 ms: 100000 messages in flight on each of 999000 links, terabytes.
  std::vector<std::string> huge = complete_graph_1000("200");
  huge.insert(huge.end(), {"--set", "network.delay_s=100"});
  const Result r = expect_rejected(kDefault, huge);
  expect_contains(r.err, "estimated memory");
  expect_contains(r.err, "for 1000 robots and 999000 links exceeds the");
  expect_contains(r.err, "GB available");

  std::vector<std::string> validate = {"validate", kDefault.string()};
  validate.insert(validate.end(), huge.begin(), huge.end());
  const Result v = run(validate);
  EXPECT_EQ(v.exit_code, 2);
  expect_contains(v.err, "estimated memory");
}

// --- graph and plot ---------------------------------------------------------------------------

TEST_F(FormationCli, GraphPrintsRingSpectrumAndDelayMargin) {
  const Result r = run({"graph", "configs/seed000_square_line.yaml"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::vector<std::string> lines = lines_of(r.out);

  std::vector<double> eig;
  for (const auto& line : lines) {
    if (line.rfind("eig(L):", 0) != 0) continue;
    std::istringstream in(line.substr(7));
    for (double v; in >> v;) eig.push_back(v);
  }
  ASSERT_EQ(eig.size(), 4u) << r.out;
  const double expected[] = {0.0, 2.0, 2.0, 4.0};
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(eig[k], expected[k], 1e-9) << r.out;

  char margin[32];
  std::snprintf(margin, sizeof margin, "%.6g", std::numbers::pi / 8.0);
  ASSERT_STREQ(margin, "0.392699");
  bool found = false;
  for (const auto& line : lines) {
    if (line.find("delay margin, no leader") == std::string::npos) continue;
    found = true;
    expect_contains(line, std::string("= ") + margin + " s");
  }
  EXPECT_TRUE(found) << r.out;
}

TEST_F(FormationCli, PlotWritesPngs) {
  const fs::path dir = sim(kTriangleLine, "r", {"--set", "time.duration_s=2"});
  const Result r = run({"plot", dir.string()});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  for (const char* name : {"xy.png", "errors.png", "inputs.png", "consensus.png"}) {
    const fs::path png = dir / "plots" / name;
    ASSERT_TRUE(fs::exists(png)) << png;
    EXPECT_EQ(read_text(png).substr(0, 8), "\x89PNG\r\n\x1a\n") << png;
  }
}

}  // namespace

// --- a run on several hosts: what is refused before anything starts ----------------------------

namespace {
const fs::path kTwoHosts = kSourceDir / "tests" / "hosts" / "two_hosts.yaml";
}  // namespace

TEST_F(FormationCli, RunOnSeveralHostsRefusesWhatItCannotDo) {
  Result r = run({"run", kTwoHosts.string(), "--transport", "shm", "--domain", "96"});
  EXPECT_EQ(r.exit_code, 2);
  expect_contains(r.err, "hosts: --transport shm: a run on several hosts is udp");
  r = run({"run", kTwoHosts.string(), "--transport", "udp", "--interface", "10.0.0.1", "--domain",
           "96"});
  EXPECT_EQ(r.exit_code, 2);
  expect_contains(r.err, "--interface: each host's address is in the scenario's hosts");
  r = run({"run", kTwoHosts.string(), "--set", "security.enabled=true", "--set",
           "security.dir=" + (tmp_ / "certs").string(), "--domain", "96"});
  EXPECT_EQ(r.exit_code, 2);
  expect_contains(r.err, "security: formation join has no identity of its own yet");
}

TEST_F(FormationCli, JoinAndFaultCheckTheirAddresses) {
  Result r =
      run({"join", "--launcher", "launcher-host", "--address", "10.0.0.2", "--domain", "96"});
  EXPECT_EQ(r.exit_code, 2);
  expect_contains(r.err, "--launcher and --address must be IPv4 addresses");
  r = run({"fault", "--domain", "96", "--launcher", "10.0.0.1", "--link", "all", "--clear"});
  EXPECT_EQ(r.exit_code, 2);
  expect_contains(r.err, "--launcher and --address go together");
  r = run({"fault", "--domain", "96", "--discovery-server", "--link", "all", "--clear"});
  EXPECT_EQ(r.exit_code, 2);
  expect_contains(r.err, "--discovery-server is for a run on several hosts");
}

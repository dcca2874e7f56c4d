#include "launcher/compare.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "core/catalog.hpp"
#include "io/run_dir.hpp"
#include "launcher/commands.hpp"
#include "scenario/scenario.hpp"

namespace formation::cli {

namespace fs = std::filesystem;

namespace {

struct Row {
  std::string scenario;  // file stem
  std::string trackers;  // distinct tracker types, in robot order
  std::string plants;
  Summary summary;
};

std::string distinct(const scenario::Scenario& sc, bool trackers) {
  std::vector<std::string> seen;
  for (long i = 0; i < sc.robot_count; ++i) {
    const std::string name = trackers ? sc.tracker_of(i).type : sc.plant_of(i).model;
    if (std::find(seen.begin(), seen.end(), name) == seen.end()) seen.push_back(name);
  }
  std::string out;
  for (const std::string& s : seen) out += (out.empty() ? "" : "+") + s;
  return out;
}

std::string g(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

const char* kHeader[] = {"scenario",        "tracker",          "plant",
                         "rms_formation_m", "max_formation_m",  "final_formation_m",
                         "rms_tracking_m",  "final_tracking_m", "iae_ms",
                         "ise_m2s",         "itae_ms2",         "control_effort",
                         "chattering",      "saturated_steps"};

std::vector<std::string> cells(const Row& r) {
  const Summary& s = r.summary;
  return {r.scenario,
          r.trackers,
          r.plants,
          g(s.rms_formation_error),
          g(s.max_formation_error),
          g(s.final_formation_error),
          g(s.rms_tracking_error),
          g(s.final_tracking_error),
          g(s.iae),
          g(s.ise),
          g(s.itae),
          g(s.control_effort),
          g(s.chattering),
          std::to_string(s.saturated_steps)};
}

std::string markdown(const std::vector<Row>& rows) {
  std::ostringstream o;
  o << "|";
  for (const char* h : kHeader) o << " " << h << " |";
  o << "\n|";
  for (std::size_t i = 0; i < std::size(kHeader); ++i) o << (i < 3 ? "---|" : "---:|");
  o << "\n";
  for (const Row& r : rows) {
    o << "|";
    for (const std::string& c : cells(r)) o << " " << c << " |";
    o << "\n";
  }
  return o.str();
}

}  // namespace

int run_compare(const CompareOptions& o) {
  std::vector<fs::path> files;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(o.dir, ec)) {
    const std::string ext = entry.path().extension().string();
    if (entry.is_regular_file() && (ext == ".yaml" || ext == ".yml")) files.push_back(entry.path());
  }
  if (ec) {
    std::fprintf(stderr, "formation compare: %s: %s\n", o.dir.c_str(), ec.message().c_str());
    return kExitBadInput;
  }
  if (files.empty()) {
    std::fprintf(stderr, "formation compare: %s: no *.yaml scenario files\n", o.dir.c_str());
    return kExitBadInput;
  }
  std::sort(files.begin(), files.end());

  // Validate (and build) every scenario before running any.
  std::vector<scenario::Scenario> scenarios;
  std::set<std::string> stems;
  for (const fs::path& f : files) {
    if (!stems.insert(f.stem().string()).second) {
      std::fprintf(stderr, "formation compare: %s: two scenarios named %s (their runs would share runs/%s)\n",
                   o.dir.c_str(), f.stem().c_str(), f.stem().c_str());
      return kExitBadInput;
    }
    scenarios.emplace_back();
    if (!load_checked(f.string(), o.overrides, scenarios.back())) return kExitBadInput;
    if (scenarios.back().has_process_faults()) {
      std::fprintf(
          stderr,
          "formation compare: %s: kill / restart faults need `formation run --mode realtime`\n",
          f.c_str());
      return kExitBadInput;
    }
  }

  fs::path out;
  try {
    out = io::create_run_dir(scenarios.front().output_dir, "compare", o.out);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "formation compare: %s\n", e.what());
    return kExitBadInput;
  }

  std::vector<Row> rows;
  for (std::size_t i = 0; i < files.size(); ++i) {
    const scenario::Scenario& sc = scenarios[i];
    const std::string stem = files[i].stem().string();
    if (!o.quiet) {
      std::fprintf(stderr, "[%zu/%zu] %s: %ld robots, %.0f s\n", i + 1, files.size(), stem.c_str(),
                   sc.robot_count, sc.duration_s);
    }
    Row r;
    r.scenario = stem;
    r.trackers = distinct(sc, true);
    r.plants = distinct(sc, false);
    try {
      fs::create_directories(out / "runs" / stem);
      r.summary = simulate_to_dir(sc, out / "runs" / stem, o.command_line, true);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "formation compare: %s: %s\n", stem.c_str(), e.what());
      return kExitFailure;
    }
    rows.push_back(r);
  }

  // The catalogue's trackers that no scenario here runs: said, not silently left out.
  std::set<std::string> used;
  for (const scenario::Scenario& sc : scenarios)
    for (long i = 0; i < sc.robot_count; ++i) used.insert(sc.tracker_of(i).type);
  std::string absent;
  for (const TrackerKind& k : tracker_kinds())
    if (!used.count(k.name)) absent += (absent.empty() ? "" : ", ") + k.name;
  std::string table = markdown(rows);
  if (!absent.empty()) {
    table += "\nNot compared here (no scenario runs them): " + absent +
             ". docs/controllers.md says why for the seeds' trackers.\n";
  }
  std::ofstream(out / "compare.md") << table;
  std::ofstream csv(out / "compare.csv");
  for (std::size_t i = 0; i < std::size(kHeader); ++i) csv << (i ? "," : "") << kHeader[i];
  csv << "\n";
  for (const Row& r : rows) {
    const auto c = cells(r);
    for (std::size_t i = 0; i < c.size(); ++i) csv << (i ? "," : "") << c[i];
    csv << "\n";
  }
  csv.close();
  std::fputs(table.c_str(), stdout);
  if (!o.quiet) std::fprintf(stderr, "written: %s (compare.md, compare.csv, runs/)\n", out.c_str());
  std::fflush(stdout);
  if (o.plot) return run_compare_plot(out.string());
  return kExitOk;
}

}  // namespace formation::cli

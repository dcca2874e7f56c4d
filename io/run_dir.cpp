#include "io/run_dir.hpp"

#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <ctime>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "core/metrics/metrics.hpp"
#include "scenario/build.hpp"

namespace formation::io {

namespace fs = std::filesystem;

std::string utc_stamp(std::chrono::system_clock::time_point t) {
  const std::time_t tt = std::chrono::system_clock::to_time_t(t);
  std::tm tm{};
  gmtime_r(&tt, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y%m%dT%H%M%SZ", &tm);
  return buf;
}

std::string format_double(double v) {
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

fs::path create_run_dir(const std::string& base, const std::string& name, const std::string& out) {
  fs::path dir;
  if (!out.empty()) {
    dir = out;
    if (fs::exists(dir / "manifest.json")) {
      throw std::runtime_error("output directory " + dir.string() +
                               " already holds a run (manifest.json); choose another --out");
    }
  } else {
    const std::string stem = name + "-" + utc_stamp(std::chrono::system_clock::now());
    dir = fs::path(base) / stem;
    for (int k = 2; fs::exists(dir); ++k) dir = fs::path(base) / (stem + "-" + std::to_string(k));
  }
  fs::create_directories(dir / "logs");
  fs::create_directories(dir / "plots");
  return dir;
}

namespace {

std::FILE* open_or_throw(const fs::path& p) {
  std::FILE* f = std::fopen(p.c_str(), "w");
  if (f == nullptr) throw std::runtime_error("cannot write " + p.string());
  return f;
}

/// Written to a temporary file and renamed over the target: a reader (another process of the
/// run loading scenario.yaml) sees the old or the new file, never a half-written one.
template <class Write>
void write_file(const fs::path& p, Write write) {
  const fs::path tmp = p.string() + ".tmp" + std::to_string(getpid());
  {
    std::ofstream out(tmp);
    write(out);
    if (!out) throw std::runtime_error("cannot write " + tmp.string());
  }
  fs::rename(tmp, p);
}

void write_text(const fs::path& p, const std::string& text) {
  write_file(p, [&](std::ostream& out) { out << text; });
}

/// The manifest's "edges" value as nlohmann::json::dump(2) writes it under a top-level key,
/// streamed: a complete graph of 1000 robots has a million edges, whose json tree would take
/// over 100 MB.
void write_edges(std::ostream& out, const std::vector<std::pair<int, int>>& edges) {
  if (edges.empty()) {
    out << "[]";
    return;
  }
  out << '[';
  for (std::size_t k = 0; k < edges.size(); ++k) {
    out << (k ? ",\n" : "\n") << "    [\n      " << edges[k].first << ",\n      " << edges[k].second
        << "\n    ]";
  }
  out << "\n  ]";
}

std::string host_name() {
  char buf[256] = {};
  if (gethostname(buf, sizeof buf - 1) != 0) return "unknown";
  return buf;
}

void append(std::string& line, double v) {
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  line.append(buf, res.ptr);
}

}  // namespace

RunRecorder::RunRecorder(fs::path dir, const scenario::Scenario& sc, const RunInfo& info)
    : dir_(std::move(dir)), accumulator_(sc.dt_s, static_cast<int>(sc.robot_count)) {
  for (int i = 0; i < static_cast<int>(sc.robot_count); ++i) {
    accumulator_.set_input_max(i, scenario::make_input_max(sc, i));
  }
  write_text(dir_ / "scenario.yaml", scenario::to_yaml(sc));

  nlohmann::json m;
  m["name"] = sc.name;
  m["version"] = FORMATION_VERSION;
  m["git_commit"] = FORMATION_GIT_COMMIT;
  m["seed"] = sc.seed;
  m["mode"] = info.mode;
  m["command"] = info.command;
  m["host"] = host_name();
  m["started_utc"] = utc_stamp(std::chrono::system_clock::now());
  m["scenario_file"] = sc.file;
  m["dt_s"] = sc.dt_s;
  m["steps"] = sc.steps();
  m["output_every"] = sc.output_every;
  nlohmann::json robots = nlohmann::json::array();
  for (long i = 0; i < sc.robot_count; ++i) {
    robots.push_back({{"id", i},
                      {"plant", info.plant_models.at(i)},
                      {"tracker", sc.tracker_of(i).type},
                      {"input_names", info.input_names.at(i)},
                      {"state_names", info.state_names.at(i)}});
  }
  m["robots"] = robots;
  m["edges"] = nlohmann::json::array();  // a placeholder: the edges are streamed into it
  const std::string text = m.dump(2) + "\n";
  // dump() escapes newlines inside strings, so this is the top-level key.
  const std::string edges_key = "\n  \"edges\": ";
  const std::size_t at = text.find(edges_key + "[]");
  if (at == std::string::npos) throw std::logic_error("manifest.json: no edges key");
  const std::size_t value_at = at + edges_key.size();
  const auto edges = graph_edges(sc.adjacency);
  write_file(dir_ / "manifest.json", [&](std::ostream& out) {
    out.write(text.data(), static_cast<std::streamsize>(value_at));
    write_edges(out, edges);
    out << text.substr(value_at + 2);
  });

  states_ = open_or_throw(dir_ / "states.csv");
  metrics_ = open_or_throw(dir_ / "metrics.csv");
  std::fputs("step,t_s,robot,x_m,y_m,theta_rad,vx_mps,vy_mps,xd_m,yd_m,ux,uy,in0,in1\n", states_);
  std::fputs(
      "step,t_s,leader_x_m,leader_y_m,leader_theta_rad,formation_rms_m,formation_max_m,"
      "tracking_rms_m,tracking_max_m,consensus_disagreement_m,reference_rms_m\n",
      metrics_);
  inputs_.resize(sc.robot_count);
}

RunRecorder::~RunRecorder() {
  if (states_ != nullptr) std::fclose(states_);
  if (metrics_ != nullptr) std::fclose(metrics_);
}

void RunRecorder::record(const StepRecord& step, bool write_rows, bool applied) {
  for (std::size_t i = 0; i < step.robots.size(); ++i) inputs_[i] = step.robots[i].input;
  accumulator_.add(step.t_s, step.metrics,
                   applied ? std::span<const PlantInput>(inputs_) : std::span<const PlantInput>());
  if (!write_rows) return;

  for (std::size_t i = 0; i < step.robots.size(); ++i) {
    const RobotRecord& r = step.robots[i];
    line_.clear();
    line_ += std::to_string(step.k);
    line_ += ',';
    append(line_, step.t_s);
    line_ += ',';
    line_ += std::to_string(i);
    for (double v :
         {r.output.position.x(), r.output.position.y(), r.output.heading_rad, r.output.velocity.x(),
          r.output.velocity.y(), r.desired.p.x(), r.desired.p.y(), r.command.x(), r.command.y()}) {
      line_ += ',';
      append(line_, v);
    }
    for (int c = 0; c < 2; ++c) {
      line_ += ',';
      append(line_, c < r.input.size() ? r.input(c) : 0.0);
    }
    line_ += '\n';
    std::fwrite(line_.data(), 1, line_.size(), states_);
  }
  const StepMetrics& m = step.metrics;
  line_.clear();
  line_ += std::to_string(step.k);
  for (double v : {step.t_s, step.leader.p.x(), step.leader.p.y(), step.leader.heading_rad,
                   m.formation_rms_m, m.formation_max_m, m.tracking_rms_m, m.tracking_max_m,
                   m.consensus_disagreement_m, m.reference_rms_m}) {
    line_ += ',';
    append(line_, v);
  }
  line_ += '\n';
  std::fwrite(line_.data(), 1, line_.size(), metrics_);
}

namespace {

/// links.csv, one row at a time, and the totals for summary.json.
class LinksCsvWriter {
 public:
  explicit LinksCsvWriter(const fs::path& dir) : out_(dir / "links.csv") {
    out_
        << "from,to,sent,delivered,dropped,delayed,delivery_ratio,age_mean_s,age_p50_s,age_p99_s\n";
  }
  void add(const LinkRow& r) {
    const double ratio =
        r.sent ? static_cast<double>(r.delivered) / static_cast<double>(r.sent) : 1.0;
    out_ << r.from << ',' << r.to << ',' << r.sent << ',' << r.delivered << ',' << r.dropped << ','
         << r.delayed << ',' << format_double(ratio) << ',' << format_double(r.age_mean_s) << ','
         << format_double(r.age_p50_s) << ',' << format_double(r.age_p99_s) << '\n';
    sent_ += r.sent;
    delivered_ += r.delivered;
    age_sum_ += r.age_mean_s;
    totals_.age_p99_s = std::max(totals_.age_p99_s, r.age_p99_s);
    ++rows_;
  }
  LinkTotals totals() const {
    LinkTotals t = totals_;
    if (sent_) t.delivery_ratio = static_cast<double>(delivered_) / static_cast<double>(sent_);
    if (rows_) t.age_mean_s = age_sum_ / static_cast<double>(rows_);
    return t;
  }

 private:
  std::ofstream out_;
  LinkTotals totals_;
  std::uint64_t sent_ = 0;
  std::uint64_t delivered_ = 0;
  double age_sum_ = 0.0;
  std::size_t rows_ = 0;
};

/// The row of agent i's k-th in-link.
LinkRow link_row(const AgentRuntime& a, int i, std::size_t k, double dt_s) {
  const auto& link = a.neighbour_link(k);
  const auto& c = link.counters();
  return {a.in_neighbours()[k],
          i,
          c.sent,
          c.delivered,
          c.dropped,
          c.delayed,
          link.age_mean_steps() * dt_s,
          static_cast<double>(link.age_percentile_steps(50)) * dt_s,
          static_cast<double>(link.age_percentile_steps(99)) * dt_s};
}

}  // namespace

LinkTotals write_links_csv(const fs::path& dir, const std::vector<LinkRow>& rows) {
  LinksCsvWriter writer(dir);
  for (const LinkRow& r : rows) writer.add(r);
  return writer.totals();
}

LinkTotals write_links_csv(const fs::path& dir, const Simulator& sim, double dt_s) {
  LinksCsvWriter writer(dir);
  for (int i = 0; i < sim.robot_count(); ++i) {
    const AgentRuntime& a = sim.agent_runtime(i);
    for (std::size_t k = 0; k < a.in_neighbours().size(); ++k) writer.add(link_row(a, i, k, dt_s));
  }
  return writer.totals();
}

void add_link_totals(const fs::path& dir, const LinkTotals& t) {
  nlohmann::json j;
  {
    std::ifstream in(dir / "summary.json");
    j = nlohmann::json::parse(in, nullptr, false);
  }
  if (j.is_discarded()) return;
  j["delivery_ratio"] = t.delivery_ratio;
  j["age_mean_s"] = t.age_mean_s;
  j["age_p99_s"] = t.age_p99_s;
  write_text(dir / "summary.json", j.dump(2) + "\n");
}

std::vector<LinkRow> link_rows(const Simulator& sim, double dt_s) {
  std::vector<LinkRow> rows;
  for (int i = 0; i < sim.robot_count(); ++i) {
    const AgentRuntime& a = sim.agent_runtime(i);
    for (std::size_t k = 0; k < a.in_neighbours().size(); ++k) {
      rows.push_back(link_row(a, i, k, dt_s));
    }
  }
  return rows;
}

std::string summary_json(const Summary& s, double wall_time_s) {
  nlohmann::json j;
  j["steps"] = s.steps;
  j["sim_time_s"] = s.sim_time_s;
  j["wall_time_s"] = wall_time_s;
  j["rms_formation_error"] = s.rms_formation_error;
  j["max_formation_error"] = s.max_formation_error;
  j["final_formation_error"] = s.final_formation_error;
  j["rms_tracking_error"] = s.rms_tracking_error;
  j["max_tracking_error"] = s.max_tracking_error;
  j["final_tracking_error"] = s.final_tracking_error;
  j["rms_reference_error"] = s.rms_reference_error;
  j["max_reference_error"] = s.max_reference_error;
  j["final_reference_error"] = s.final_reference_error;
  j["mse"] = s.mse;
  j["iae"] = s.iae;
  j["ise"] = s.ise;
  j["itae"] = s.itae;
  j["settling_time_s"] = s.settling_time_s ? nlohmann::json(*s.settling_time_s) : nlohmann::json();
  j["formation_settling_time_s"] =
      s.formation_settling_time_s ? nlohmann::json(*s.formation_settling_time_s) : nlohmann::json();
  j["control_effort"] = s.control_effort;
  j["chattering"] = s.chattering;
  j["saturated_steps"] = s.saturated_steps;
  // NaN (too little above the floor to fit) is written as null.
  j["formation_growth_rate"] = s.formation_growth_rate;
  j["formation_growth_fit"] = {{"from_s", s.formation_growth_fit_from_s},
                               {"to_s", s.formation_growth_fit_to_s},
                               {"samples", s.formation_growth_fit_samples}};
  return j.dump(2) + "\n";
}

Summary RunRecorder::finish(double wall_time_s) {
  std::fflush(states_);
  std::fflush(metrics_);
  const Summary s = accumulator_.summary();
  write_text(dir_ / "summary.json", summary_json(s, wall_time_s));
  return s;
}

}  // namespace formation::io

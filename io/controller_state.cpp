#include "io/controller_state.hpp"

#include <charconv>
#include <fstream>
#include <stdexcept>

#include "io/run_dir.hpp"

namespace formation::io {

namespace fs = std::filesystem;

ControllerStateWriter::ControllerStateWriter(const fs::path& file) {
  file_ = std::fopen(file.c_str(), "a");
  if (file_ == nullptr) throw std::runtime_error("cannot write " + file.string());
  if (std::ftell(file_) == 0) std::fprintf(file_, "%s\n", kControllerStateHeader);
}

ControllerStateWriter::~ControllerStateWriter() {
  if (file_ != nullptr) std::fclose(file_);
}

void ControllerStateWriter::write(long k, double t_s, int robot, const AgentController& agent,
                                  bool flush) {
  if (robot < 0) throw std::invalid_argument("ControllerStateWriter: negative robot id");
  if (static_cast<std::size_t>(robot) >= names_.size()) names_.resize(robot + 1);
  std::vector<std::string>& names = names_[robot];
  if (names.empty()) names = agent.state_names();
  values_.clear();
  agent.append_state_values(values_);
  if (values_.size() != names.size()) {
    throw std::logic_error("controller state of robot " + std::to_string(robot) +
                           " changed its size during the run");
  }
  write_values(k, t_s, robot, names, values_, flush);
}

void ControllerStateWriter::write_values(long k, double t_s, int robot,
                                         std::span<const std::string> names,
                                         std::span<const double> values, bool flush) {
  if (names.size() != values.size())
    throw std::logic_error("ControllerStateWriter: names and values differ in size");
  const std::string prefix =
      std::to_string(k) + ',' + format_double(t_s) + ',' + std::to_string(robot) + ',';
  for (std::size_t i = 0; i < names.size(); ++i) {
    line_ = prefix;
    line_ += names[i];
    line_ += ',';
    line_ += format_double(values[i]);
    line_ += '\n';
    std::fwrite(line_.data(), 1, line_.size(), file_);
  }
  if (flush) std::fflush(file_);
}

fs::path agent_controller_state_file(const fs::path& run_dir, int robot) {
  return run_dir / "logs" / ("agent" + std::to_string(robot) + ".controller_state.csv");
}

namespace {

/// The step of a row ("step,..."); -1 for a header or a malformed line.
long row_step(const std::string& line) {
  long step = -1;
  const auto r = std::from_chars(line.data(), line.data() + line.size(), step);
  if (r.ec != std::errc() || r.ptr == line.data() + line.size() || *r.ptr != ',') return -1;
  return step;
}

struct Cursor {
  std::ifstream in;
  std::string line;
  long step = -1;
  bool open = false;
  void advance() {
    step = -1;
    while (std::getline(in, line)) {
      step = row_step(line);
      if (step >= 0) return;
    }
    open = false;
  }
};

}  // namespace

long merge_controller_state(const fs::path& run_dir, int robots) {
  return merge_robot_rows(run_dir, robots, "controller_state.csv",
                          [&](int i) { return agent_controller_state_file(run_dir, i); });
}

long merge_robot_rows(const fs::path& run_dir, int robots, const std::string& out_name,
                      const std::function<fs::path(int)>& file_of) {
  std::vector<Cursor> cursors(static_cast<std::size_t>(robots));
  bool any = false;
  for (int i = 0; i < robots; ++i) {
    Cursor& c = cursors[i];
    c.in.open(file_of(i));
    c.open = c.in.is_open();
    if (c.open) {
      any = true;
      c.advance();
    }
  }
  if (!any) return 0;
  const fs::path out_path = run_dir / out_name;
  std::ofstream out(out_path);
  if (!out) throw std::runtime_error("cannot write " + out_path.string());
  out << kControllerStateHeader << '\n';
  long rows = 0;
  while (true) {
    long step = -1;
    for (const Cursor& c : cursors)
      if (c.open && (step < 0 || c.step < step)) step = c.step;
    if (step < 0) break;
    for (Cursor& c : cursors) {
      while (c.open && c.step == step) {
        out << c.line << '\n';
        ++rows;
        c.advance();
      }
    }
  }
  return rows;
}

std::optional<LoggedState> last_logged_state(const fs::path& file,
                                             const std::vector<std::string>& names) {
  std::ifstream in(file);
  if (!in) return std::nullopt;
  std::optional<LoggedState> best;
  LoggedState block;
  bool in_block = false;
  bool block_ok = false;
  auto close_block = [&] {
    if (in_block && block_ok && block.values.size() == names.size()) best = block;
  };
  std::string line;
  while (std::getline(in, line)) {
    const long step = row_step(line);
    if (step < 0) continue;
    if (!in_block || step != block.step) {
      close_block();
      block = LoggedState{step, {}};
      in_block = true;
      block_ok = true;
    }
    if (!block_ok) continue;
    const std::size_t matched = block.values.size();
    // step,t_s,robot,variable,value: the variable is the fourth field, the value the fifth.
    const std::size_t c3 = line.find(',', line.find(',', line.find(',') + 1) + 1);
    const std::size_t c4 = c3 == std::string::npos ? c3 : line.find(',', c3 + 1);
    if (c4 == std::string::npos || matched >= names.size() ||
        line.compare(c3 + 1, c4 - c3 - 1, names[matched]) != 0) {
      block_ok = false;
      continue;
    }
    double v = 0.0;
    const auto r = std::from_chars(line.data() + c4 + 1, line.data() + line.size(), v);
    if (r.ec != std::errc() || r.ptr != line.data() + line.size()) {
      block_ok = false;
      continue;
    }
    block.values.push_back(v);
  }
  close_block();
  return best;
}

}  // namespace formation::io

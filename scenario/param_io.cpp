#include "scenario/param_io.hpp"

#include <deque>
#include <optional>
#include <vector>

namespace formation::scenario {
namespace {

const std::vector<std::string> kSignalKinds = {"constant", "sinusoid", "random"};

class Reader final : public FieldVisitor {
 public:
  explicit Reader(MapReader& map) { maps_.push_back(&map); }

  void number(const std::string& key, double& value, const Bounds& b, const std::string&) override {
    value = top().number(key, value, b);
  }
  void numbers(const std::string& key, std::span<double* const> parts, const Bounds& b,
               const std::string&) override {
    std::vector<double> fallback;
    for (double* p : parts) fallback.push_back(*p);
    const std::vector<double> v = top().numbers(key, parts.size(), fallback, b);
    for (std::size_t i = 0; i < parts.size(); ++i) *parts[i] = v[i];
  }
  void integer(const std::string& key, long& value, const Bounds& b, const std::string&) override {
    value = top().integer(key, value, b);
  }
  void flag(const std::string& key, bool& value, const std::string&) override {
    value = top().boolean(key, value);
  }
  void points(const std::string& key, std::vector<Vec2>& value, std::size_t min_points,
              const std::string&) override {
    MapReader& m = top();
    const YAML::Node pts = m.node(key);
    const std::string path = m.path_of(key);
    if (!pts.IsDefined()) {
      if (!value.empty()) return;
      m.fail(key, "required (a list of at least " + std::to_string(min_points) + " points [x, y])");
    }
    if (!pts.IsSequence() || pts.size() < min_points) {
      fail_at(pts, path, *m.source(),
              "expected at least " + std::to_string(min_points) + " points [x, y]");
    }
    value.clear();
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const std::string ip = path + "." + std::to_string(i);
      if (!pts[i].IsSequence() || pts[i].size() != 2)
        fail_at(pts[i], ip, *m.source(), "expected [x, y] in m");
      value.emplace_back(read_number(pts[i][0], ip + ".0", *m.source(), Range::any()),
                         read_number(pts[i][1], ip + ".1", *m.source(), Range::any()));
    }
  }
  void signal(const std::string& key, SignalSpec& value, const std::string&) override {
    value = read_signal(top(), key);
  }
  void begin_group(const std::string& key, const std::string&) override {
    groups_.push_back(top().map(key, true));
    maps_.push_back(&groups_.back());
  }
  void end_group() override {
    maps_.back()->finish();
    maps_.pop_back();
    groups_.pop_back();
  }

 private:
  MapReader& top() { return *maps_.back(); }
  std::vector<MapReader*> maps_;
  std::deque<MapReader> groups_;  // stable addresses
};

class Writer final : public FieldVisitor {
 public:
  explicit Writer(YAML::Emitter& e) : e_(e) {}
  void number(const std::string& key, double& value, const Bounds&, const std::string&) override {
    e_ << YAML::Key << key << YAML::Value << value;
  }
  void numbers(const std::string& key, std::span<double* const> parts, const Bounds&,
               const std::string&) override {
    e_ << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (double* p : parts) e_ << *p;
    e_ << YAML::EndSeq;
  }
  void integer(const std::string& key, long& value, const Bounds&, const std::string&) override {
    e_ << YAML::Key << key << YAML::Value << value;
  }
  void flag(const std::string& key, bool& value, const std::string&) override {
    e_ << YAML::Key << key << YAML::Value << value;
  }
  void points(const std::string& key, std::vector<Vec2>& value, std::size_t,
              const std::string&) override {
    e_ << YAML::Key << key << YAML::Value << YAML::BeginSeq;
    for (const Vec2& p : value)
      e_ << YAML::Flow << YAML::BeginSeq << p.x() << p.y() << YAML::EndSeq;
    e_ << YAML::EndSeq;
  }
  void signal(const std::string& key, SignalSpec& value, const std::string&) override {
    emit_signal(e_, key, value);
  }
  void begin_group(const std::string& key, const std::string&) override {
    e_ << YAML::Key << key << YAML::Value << YAML::BeginMap;
  }
  void end_group() override { e_ << YAML::EndMap; }

 private:
  YAML::Emitter& e_;
};

}  // namespace

void read_params(MapReader& map, Params& params) {
  Reader r(map);
  params.visit(r);
}

void emit_params(YAML::Emitter& e, const Params& params) {
  Writer w(e);
  params.inspect(w);
}

SignalSpec read_signal(MapReader& parent, const std::string& key) {
  SignalSpec s;
  if (!parent.has(key)) {
    parent.node(key);
    return s;
  }
  const YAML::Node n = parent.node(key);
  if (n.IsScalar()) {
    s.kind = "constant";
    s.offset = read_number(n, parent.path_of(key), *parent.source(), Range::any());
    return s;
  }
  MapReader m(n, parent.path_of(key), parent.source());
  s.kind = m.choice("kind", kSignalKinds);
  if (s.kind == "constant") {
    s.offset = m.number("value", Range::any());
  } else if (s.kind == "sinusoid") {
    s.offset = m.number("offset", 0.0, Range::any());
    s.amplitude = m.number("amplitude", Range::any());
    s.frequency_hz = m.number("frequency_hz", Range::non_negative());
    s.phase_rad = m.number("phase_rad", 0.0, Range::any());
  } else {
    s.offset = m.number("offset", 0.0, Range::any());
    s.rms = m.number("rms", Range::non_negative());
    s.max_frequency_hz = m.number("max_frequency_hz", 1.0, Range::left_open(0.0, 1e6));
    s.terms = m.integer("terms", 8, Range::closed(1, 1000));
  }
  m.finish();
  return s;
}

void emit_signal(YAML::Emitter& e, const std::string& key, const SignalSpec& s) {
  e << YAML::Key << key << YAML::Value << YAML::BeginMap << YAML::Key << "kind" << YAML::Value
    << s.kind;
  if (s.kind == "constant") {
    e << YAML::Key << "value" << YAML::Value << s.offset;
  } else if (s.kind == "sinusoid") {
    e << YAML::Key << "offset" << YAML::Value << s.offset << YAML::Key << "amplitude" << YAML::Value
      << s.amplitude << YAML::Key << "frequency_hz" << YAML::Value << s.frequency_hz << YAML::Key
      << "phase_rad" << YAML::Value << s.phase_rad;
  } else {
    e << YAML::Key << "offset" << YAML::Value << s.offset << YAML::Key << "rms" << YAML::Value
      << s.rms << YAML::Key << "max_frequency_hz" << YAML::Value << s.max_frequency_hz << YAML::Key
      << "terms" << YAML::Value << s.terms;
  }
  e << YAML::EndMap;
}

}  // namespace formation::scenario

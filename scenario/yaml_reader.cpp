#include "scenario/yaml_reader.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace formation::scenario {

namespace {

std::string format_number(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t sub = prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, sub});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

std::string join(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& s : items) out += (out.empty() ? "" : ", ") + s;
  return out;
}

std::string scalar_text(const YAML::Node& n) {
  if (n.IsScalar()) return "'" + n.Scalar() + "'";
  if (n.IsSequence()) return "a list";
  if (n.IsMap()) return "a map";
  return "nothing";
}

bool is_overridden(const std::string& path, const Source& source) {
  for (const auto& p : source.overridden) {
    // The path was set on the command line, lies below a set path, or was created by one.
    if (path == p || path.rfind(p + ".", 0) == 0 || p.rfind(path + ".", 0) == 0) return true;
  }
  return false;
}

}  // namespace

std::string location(const YAML::Node& node, const std::string& path, const Source& source) {
  if (is_overridden(path, source)) return "--set " + path;
  std::string loc = source.file;
  if (node.IsDefined()) {
    const YAML::Mark mark = node.Mark();
    if (mark.line >= 0) {
      loc += ":" + std::to_string(mark.line + 1) + ":" + std::to_string(mark.column + 1);
    }
  }
  return loc + ": " + path;
}

void fail_at(const YAML::Node& node, const std::string& path, const Source& source,
             const std::string& message) {
  throw ScenarioError(location(node, path, source) + ": " + message);
}

double read_number(const YAML::Node& node, const std::string& path, const Source& source,
                   Range range) {
  if (!node.IsScalar()) fail_at(node, path, source, "expected a number, got " + scalar_text(node));
  double v = 0.0;
  try {
    v = node.as<double>();
  } catch (const YAML::Exception&) {
    fail_at(node, path, source, "expected a number, got " + scalar_text(node));
  }
  if (!range.contains(v)) {
    fail_at(node, path, source,
            "value " + format_number(v) + " is out of range: expected " + range.describe());
  }
  return v;
}

MapReader::MapReader(YAML::Node node, std::string path, std::shared_ptr<const Source> source,
                     bool allow_missing)
    : node_(std::move(node)), path_(std::move(path)), source_(std::move(source)) {
  if (!node_.IsDefined() || node_.IsNull()) {
    if (allow_missing) {
      node_ = YAML::Node(YAML::NodeType::Map);
      return;
    }
    throw ScenarioError(source_->file + ": " + (path_.empty() ? "<top level>" : path_) +
                        ": required section is missing");
  }
  if (!node_.IsMap()) {
    fail_at(node_, path_.empty() ? "<top level>" : path_, *source_,
            "expected a map of keys, got " + scalar_text(node_));
  }
}

std::string MapReader::path_of(const std::string& key) const {
  return path_.empty() ? key : path_ + "." + key;
}

bool MapReader::has(const std::string& key) const {
  const YAML::Node n = node_[key];
  return n.IsDefined() && !n.IsNull();
}

YAML::Node MapReader::get(const std::string& key) {
  used_.insert(key);
  return node_[key];
}

void MapReader::missing(const std::string& key, const std::string& message) const {
  // A misspelled required key is reported as the unknown key it is, at its own line.
  for (const auto& kv : node_) {
    const std::string other = kv.first.Scalar();
    if (used_.count(other) != 0 || other == key) continue;
    if (edit_distance(other, key) <= 2) {
      fail_at(kv.first, path_of(other), *source_, "unknown key (did you mean '" + key + "'?)");
    }
  }
  fail(key, message);
}

void MapReader::fail(const std::string& key, const std::string& message) const {
  fail_at(node_[key].IsDefined() ? node_[key] : node_, path_of(key), *source_, message);
}

double MapReader::number(const std::string& key, Range range) {
  if (!has(key)) missing(key, "required key is missing (expected " + range.describe() + ")");
  return read_number(get(key), path_of(key), *source_, range);
}

double MapReader::number(const std::string& key, double fallback, Range range) {
  if (!has(key)) {
    used_.insert(key);
    return fallback;
  }
  return number(key, range);
}

long MapReader::integer(const std::string& key, Range range) {
  const double v = number(key, range);
  if (std::floor(v) != v) fail(key, "expected an integer, got " + format_number(v));
  return static_cast<long>(v);
}

long MapReader::integer(const std::string& key, long fallback, Range range) {
  if (!has(key)) {
    used_.insert(key);
    return fallback;
  }
  return integer(key, range);
}

bool MapReader::boolean(const std::string& key, bool fallback) {
  if (!has(key)) {
    used_.insert(key);
    return fallback;
  }
  const YAML::Node n = get(key);
  if (n.IsScalar()) {
    const std::string s = n.Scalar();
    if (s == "true") return true;
    if (s == "false") return false;
  }
  fail(key, "expected true or false, got " + scalar_text(n));
}

std::string MapReader::text(const std::string& key) {
  if (!has(key)) missing(key, "required key is missing");
  const YAML::Node n = get(key);
  if (!n.IsScalar()) fail(key, "expected a string, got " + scalar_text(n));
  return n.Scalar();
}

std::string MapReader::text(const std::string& key, const std::string& fallback) {
  if (!has(key)) {
    used_.insert(key);
    return fallback;
  }
  return text(key);
}

std::string MapReader::choice(const std::string& key, const std::vector<std::string>& choices) {
  if (!has(key)) missing(key, "required key is missing (one of: " + join(choices) + ")");
  const std::string v = text(key);
  if (std::find(choices.begin(), choices.end(), v) == choices.end()) {
    fail(key, "unknown value '" + v + "': expected one of " + join(choices));
  }
  return v;
}

std::string MapReader::choice(const std::string& key, const std::string& fallback,
                              const std::vector<std::string>& choices) {
  if (!has(key)) {
    used_.insert(key);
    return fallback;
  }
  return choice(key, choices);
}

std::vector<double> MapReader::numbers(const std::string& key, std::size_t count,
                                       const std::vector<double>& fallback, Range range) {
  if (!has(key)) {
    used_.insert(key);
    return fallback;
  }
  const YAML::Node n = get(key);
  if (!n.IsSequence() || n.size() != count) {
    fail(key, "expected a list of " + std::to_string(count) + " numbers, got " + scalar_text(n) +
                  (n.IsSequence() ? " of " + std::to_string(n.size()) : ""));
  }
  std::vector<double> out;
  for (std::size_t i = 0; i < count; ++i) {
    out.push_back(read_number(n[i], path_of(key) + "." + std::to_string(i), *source_, range));
  }
  return out;
}

MapReader MapReader::map(const std::string& key, bool allow_missing) {
  const YAML::Node n = get(key);
  if (!n.IsDefined() || n.IsNull()) {
    if (!allow_missing) missing(key, "required section is missing");
    return MapReader(YAML::Node(YAML::NodeType::Map), path_of(key), source_, true);
  }
  return MapReader(n, path_of(key), source_, allow_missing);
}

YAML::Node MapReader::node(const std::string& key) { return get(key); }

void MapReader::finish() const {
  std::vector<std::string> accepted(used_.begin(), used_.end());
  for (const auto& kv : node_) {
    const std::string key = kv.first.Scalar();
    if (used_.count(key) != 0) continue;
    std::string hint;
    std::size_t best = 3;
    for (const auto& a : accepted) {
      const std::size_t d = edit_distance(key, a);
      if (d < best) {
        best = d;
        hint = " (did you mean '" + a + "'?)";
      }
    }
    fail_at(kv.first, path_of(key), *source_,
            "unknown key" + hint + "; accepted here: " + (accepted.empty() ? "none" : join(accepted)));
  }
}

namespace {

std::vector<std::string> split_path(const std::string& path) {
  std::vector<std::string> parts;
  std::string cur;
  for (char c : path) {
    if (c == '.') {
      parts.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  parts.push_back(cur);
  return parts;
}

bool is_index(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

}  // namespace

void apply_override(YAML::Node& root, const std::string& assignment, Source& source) {
  const std::size_t eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw ScenarioError("--set " + assignment + ": expected key.path=value");
  }
  const std::string path = assignment.substr(0, eq);
  const std::string text = assignment.substr(eq + 1);
  if (text.find_first_not_of(" \t") == std::string::npos) {
    throw ScenarioError("--set " + path + ": empty value (write the value, or null to use the default)");
  }
  const std::vector<std::string> parts = split_path(path);
  for (const auto& p : parts) {
    if (p.empty()) throw ScenarioError("--set " + assignment + ": empty key in path '" + path + "'");
  }
  YAML::Node value;
  try {
    value = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ScenarioError("--set " + path + ": cannot parse value '" + text + "': " + e.msg);
  }
  if (!root.IsDefined() || root.IsNull()) root = YAML::Node(YAML::NodeType::Map);

  // Walk down with fresh handles (YAML::Node assignment would alias, not descend).
  std::vector<YAML::Node> chain{root};
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    YAML::Node cur = chain.back();
    const std::string& key = parts[i];
    YAML::Node next;
    if (cur.IsSequence()) {
      if (!is_index(key) || std::stoul(key) >= cur.size()) {
        throw ScenarioError("--set " + path + ": '" + key + "' is not an index of the list (size " +
                            std::to_string(cur.size()) + ")");
      }
      next = cur[std::stoul(key)];
    } else {
      if (!cur.IsMap() && !cur.IsNull()) {
        throw ScenarioError("--set " + path + ": cannot descend into the scalar at '" + key + "'");
      }
      next = cur[key];
      if (!next.IsDefined() || next.IsNull()) {
        cur[key] = YAML::Node(YAML::NodeType::Map);
        next = cur[key];
      }
    }
    chain.push_back(next);
  }
  YAML::Node parent = chain.back();
  const std::string& last = parts.back();
  if (parent.IsSequence()) {
    if (!is_index(last) || std::stoul(last) >= parent.size()) {
      throw ScenarioError("--set " + path + ": '" + last + "' is not an index of the list");
    }
    parent[std::stoul(last)] = value;
  } else if (parent.IsMap() || parent.IsNull()) {
    parent[last] = value;
  } else {
    throw ScenarioError("--set " + path + ": the parent of '" + last + "' is a scalar");
  }
  source.overridden.insert(path);
}

}  // namespace formation::scenario

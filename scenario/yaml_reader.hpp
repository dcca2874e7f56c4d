#pragma once
/// Strict reading of YAML maps: every key is looked up by name with a type and a range, and
/// whatever is left over is an error naming file:line:column, the key path and the keys that
/// are accepted there. Values that came from `--set` are reported as such.

#include <yaml-cpp/yaml.h>

#include <memory>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/params.hpp"

namespace formation::scenario {

/// A configuration error. what() is the complete user-facing message.
class ScenarioError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Where values come from: the file name and the key paths overridden on the command line.
struct Source {
  std::string file;
  std::set<std::string> overridden;
};

/// Closed or half-open numeric range (core/params.hpp); describe() gives e.g. "in (0, 1]".
using Range = Bounds;

class MapReader {
 public:
  /// Throws ScenarioError unless node is a map (a missing node counts as an empty map when
  /// allow_missing is true).
  MapReader(YAML::Node node, std::string path, std::shared_ptr<const Source> source,
            bool allow_missing = false);

  bool has(const std::string& key) const;
  double number(const std::string& key, Range range);  // required
  double number(const std::string& key, double fallback, Range range);
  long integer(const std::string& key, Range range);  // required
  long integer(const std::string& key, long fallback, Range range);
  bool boolean(const std::string& key, bool fallback);
  std::string text(const std::string& key);  // required
  std::string text(const std::string& key, const std::string& fallback);
  /// One of `choices`; the error lists them.
  std::string choice(const std::string& key, const std::vector<std::string>& choices);
  std::string choice(const std::string& key, const std::string& fallback,
                     const std::vector<std::string>& choices);
  /// Fixed-length list of numbers, e.g. a 2-vector.
  std::vector<double> numbers(const std::string& key, std::size_t count,
                              const std::vector<double>& fallback, Range range);
  /// Sub-map reader (marks the key as used).
  MapReader map(const std::string& key, bool allow_missing = false);
  /// Raw node (marks the key as used); undefined if absent.
  YAML::Node node(const std::string& key);
  /// Full path of a key below this map, e.g. "robots.plant.model".
  std::string path_of(const std::string& key) const;
  const std::string& path() const { return path_; }
  const std::shared_ptr<const Source>& source() const { return source_; }

  /// Throws for the first key that no accessor asked for.
  void finish() const;

  /// "file:line:col: path: message" (or "--set path: message").
  [[noreturn]] void fail(const std::string& key, const std::string& message) const;

 private:
  YAML::Node get(const std::string& key);
  [[noreturn]] void missing(const std::string& key, const std::string& message) const;
  YAML::Node node_;
  std::string path_;
  std::shared_ptr<const Source> source_;
  std::set<std::string> used_;
};

/// Location prefix of a node for error messages.
std::string location(const YAML::Node& node, const std::string& path, const Source& source);
[[noreturn]] void fail_at(const YAML::Node& node, const std::string& path, const Source& source,
                          const std::string& message);

/// Reads a scalar number; throws ScenarioError naming path for non-numbers or out-of-range.
double read_number(const YAML::Node& node, const std::string& path, const Source& source,
                   Range range);

/// Applies "a.b.c=value" to root (value parsed as YAML, so lists and maps work). Sequence
/// elements are addressed by index ("robots.initial.0.x=1"). Throws ScenarioError.
void apply_override(YAML::Node& root, const std::string& assignment, Source& source);

}  // namespace formation::scenario

#pragma once
/// Named numeric parameters of a plant, tracker or trajectory kind, described once by a table
/// of fields. The scenario reader reads exactly these keys (with their ranges), `to_yaml`
/// writes them back, and configs/README.md lists them: a model adds a parameter in one place.

#include <string>
#include <utility>
#include <vector>

namespace formation {

struct ParamField {
  std::string key;               // YAML key, unit-suffixed: "m_p_kg", "gain_theta"
  std::vector<double> fallback;  // size 1: a scalar; size n: a fixed-length list
  double min = -1e300;           // accepted range of every entry
  double max = 1e300;
  bool min_open = false;  // (min, max] instead of [min, max]
  std::string help;       // one line: meaning, unit, where it comes from
};

/// Values for a table of fields, in the table's order.
class ParamValues {
 public:
  ParamValues() = default;
  explicit ParamValues(const std::vector<ParamField>& fields);  // the fallbacks
  /// Replaces a value; throws std::invalid_argument for an unknown key or a wrong size.
  void set(const std::string& key, std::vector<double> value);
  /// Scalar value; throws std::invalid_argument if the key is unknown or not a scalar.
  double get(const std::string& key) const;
  /// List value (any size); throws std::invalid_argument if unknown.
  const std::vector<double>& list(const std::string& key) const;
  const std::vector<std::pair<std::string, std::vector<double>>>& items() const { return items_; }

 private:
  std::vector<std::pair<std::string, std::vector<double>>> items_;
};

}  // namespace formation

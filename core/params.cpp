#include "core/params.hpp"

#include <stdexcept>

namespace formation {

ParamValues::ParamValues(const std::vector<ParamField>& fields) {
  for (const ParamField& f : fields) items_.emplace_back(f.key, f.fallback);
}

void ParamValues::set(const std::string& key, std::vector<double> value) {
  for (auto& [k, v] : items_) {
    if (k != key) continue;
    if (v.size() != value.size()) {
      throw std::invalid_argument("parameter " + key + " takes " + std::to_string(v.size()) +
                                  " values, got " + std::to_string(value.size()));
    }
    v = std::move(value);
    return;
  }
  throw std::invalid_argument("unknown parameter " + key);
}

const std::vector<double>& ParamValues::list(const std::string& key) const {
  for (const auto& [k, v] : items_) {
    if (k == key) return v;
  }
  throw std::invalid_argument("unknown parameter " + key);
}

double ParamValues::get(const std::string& key) const {
  const std::vector<double>& v = list(key);
  if (v.size() != 1) throw std::invalid_argument("parameter " + key + " is a list, not a number");
  return v[0];
}

}  // namespace formation

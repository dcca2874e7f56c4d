#include "core/params.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace formation {

namespace {

std::string format_number(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

}  // namespace

bool Bounds::contains(double v) const {
  if (!std::isfinite(v)) return false;
  if (min_open ? !(v > min) : !(v >= min)) return false;
  if (max_open ? !(v < max) : !(v <= max)) return false;
  return true;
}

std::string Bounds::describe() const {
  const bool no_min = min <= -1e300;
  const bool no_max = max >= 1e300;
  if (no_min && no_max) return "a finite number";
  if (no_max) return std::string(min_open ? "> " : ">= ") + format_number(min);
  if (no_min) return std::string(max_open ? "< " : "<= ") + format_number(max);
  return std::string("in ") + (min_open ? "(" : "[") + format_number(min) + ", " +
         format_number(max) + (max_open ? ")" : "]");
}

void FieldVisitor::vec2(const std::string& key, Vec2& v, const Bounds& bounds,
                        const std::string& help) {
  double* const parts[] = {&v.x(), &v.y()};
  numbers(key, parts, bounds, help);
}

void FieldVisitor::vec3(const std::string& key, Vec3& v, const Bounds& bounds,
                        const std::string& help) {
  double* const parts[] = {&v.x(), &v.y(), &v.z()};
  numbers(key, parts, bounds, help);
}

namespace {

/// Counts the fields it is shown.
class FieldCounter final : public FieldVisitor {
 public:
  int count = 0;
  void number(const std::string&, double&, const Bounds&, const std::string&) override { ++count; }
  void numbers(const std::string&, std::span<double* const>, const Bounds&,
               const std::string&) override {
    ++count;
  }
  void integer(const std::string&, long&, const Bounds&, const std::string&) override { ++count; }
  void flag(const std::string&, bool&, const std::string&) override { ++count; }
  void points(const std::string&, std::vector<Vec2>&, std::size_t, const std::string&) override {
    ++count;
  }
  void signal(const std::string&, SignalSpec&, const std::string&) override { ++count; }
  void begin_group(const std::string&, const std::string&) override { ++count; }
  void end_group() override {}
};

/// Finds one number field by its key path; reads or writes it.
class FieldByKey final : public FieldVisitor {
 public:
  FieldByKey(std::string key, const std::vector<double>* write)
      : key_(std::move(key)), write_(write) {}
  std::vector<double> found;
  bool hit = false;

  void number(const std::string& key, double& v, const Bounds&, const std::string&) override {
    double* const parts[] = {&v};
    visit_numbers(key, parts);
  }
  void numbers(const std::string& key, std::span<double* const> parts, const Bounds&,
               const std::string&) override {
    visit_numbers(key, parts);
  }
  void integer(const std::string& key, long& v, const Bounds&, const std::string&) override {
    double d = static_cast<double>(v);
    double* const parts[] = {&d};
    visit_numbers(key, parts);
    if (hit && prefix_ + key == key_ && write_ != nullptr) {
      if (d != std::floor(d)) throw std::invalid_argument("parameter " + key_ + " is an integer");
      v = static_cast<long>(d);
    }
  }
  void flag(const std::string& key, bool&, const std::string&) override { not_numbers(key); }
  void points(const std::string& key, std::vector<Vec2>&, std::size_t,
              const std::string&) override {
    not_numbers(key);
  }
  void signal(const std::string& key, SignalSpec&, const std::string&) override {
    not_numbers(key);
  }
  void begin_group(const std::string& key, const std::string&) override { prefix_ += key + "."; }
  void end_group() override {
    prefix_.pop_back();
    prefix_.erase(prefix_.rfind('.') == std::string::npos ? 0 : prefix_.rfind('.') + 1);
  }

 private:
  void visit_numbers(const std::string& key, std::span<double* const> parts) {
    if (prefix_ + key != key_) return;
    hit = true;
    if (write_ != nullptr) {
      if (write_->size() != parts.size()) {
        throw std::invalid_argument("parameter " + key_ + " takes " + std::to_string(parts.size()) +
                                    " values, got " + std::to_string(write_->size()));
      }
      for (std::size_t i = 0; i < parts.size(); ++i) *parts[i] = (*write_)[i];
    }
    for (double* p : parts) found.push_back(*p);
  }
  void not_numbers(const std::string& key) {
    if (prefix_ + key == key_)
      throw std::invalid_argument("parameter " + key_ + " is not a number list");
  }
  std::string key_;
  const std::vector<double>* write_;
  std::string prefix_;
};

}  // namespace

std::vector<double> Params::numbers(const std::string& key) const {
  FieldByKey f(key, nullptr);
  inspect(f);
  if (!f.hit) throw std::invalid_argument("unknown parameter " + key);
  return f.found;
}

void Params::set(const std::string& key, const std::vector<double>& values) {
  FieldByKey f(key, &values);
  visit(f);
  if (!f.hit) throw std::invalid_argument("unknown parameter " + key);
}

bool Params::empty() const {
  FieldCounter c;
  inspect(c);
  return c.count == 0;
}

}  // namespace formation

#include "core/control/state.hpp"

namespace formation {

namespace {

class NameVisitor final : public StateVisitor {
 public:
  NameVisitor(std::string_view prefix, std::vector<std::string>& out)
      : prefix_(prefix), out_(out) {}
  void number(std::string_view name, int row, int col, double&) override {
    std::string s(prefix_);
    s += name;
    if (row >= 0) s += "[" + std::to_string(row) + "]";
    if (col >= 0) s += "[" + std::to_string(col) + "]";
    out_.push_back(std::move(s));
  }

 private:
  std::string_view prefix_;
  std::vector<std::string>& out_;
};

class ValueVisitor final : public StateVisitor {
 public:
  explicit ValueVisitor(std::vector<double>& out) : out_(out) {}
  void number(std::string_view, int, int, double& value) override { out_.push_back(value); }

 private:
  std::vector<double>& out_;
};

class CountVisitor final : public StateVisitor {
 public:
  void number(std::string_view, int, int, double&) override { ++count; }
  std::size_t count = 0;
};

class AssignVisitor final : public StateVisitor {
 public:
  explicit AssignVisitor(std::span<const double> values) : values_(values) {}
  void number(std::string_view, int, int, double& value) override { value = values_[next_++]; }

 private:
  std::span<const double> values_;
  std::size_t next_ = 0;
};

}  // namespace

// The visitors only read the struct, except AssignVisitor; visit() is non-const because
// fields() names each member by reference for both directions.
std::vector<std::string> ControllerState::names(std::string_view prefix) const {
  std::vector<std::string> out;
  NameVisitor v(prefix, out);
  const_cast<ControllerState*>(this)->visit(v);
  return out;
}

void ControllerState::append_values(std::vector<double>& out) const {
  ValueVisitor v(out);
  const_cast<ControllerState*>(this)->visit(v);
}

std::vector<double> ControllerState::values() const {
  std::vector<double> out;
  append_values(out);
  return out;
}

std::size_t ControllerState::size() const {
  CountVisitor v;
  const_cast<ControllerState*>(this)->visit(v);
  return v.count;
}

void ControllerState::assign(std::span<const double> values) {
  const std::size_t n = size();
  if (values.size() != n) {
    throw std::invalid_argument("controller state has " + std::to_string(n) + " numbers, got " +
                                std::to_string(values.size()));
  }
  AssignVisitor v(values);
  visit(v);
}

}  // namespace formation

#pragma once
/// The explicit state of a controller (tracker or consensus law): Drake's shape, where the
/// controller object holds only its parameters and is const, and every number that changes from
/// step to step lives in a State value the caller owns.
///
/// A controller declares its state as a plain struct with one member function that names each
/// number once:
///
///     struct State {
///       Vec2 integral = Vec2::Zero();  // int (v_d - v) dt
///       bool started = false;
///       void fields(StateVisitor& v) {
///         v.vector("integral", integral);
///         v.flag("started", started);
///       }
///     };
///
/// ControllerState carries any such struct, typed for the controller (get<State>()) and as
/// named numbers for everyone else: a test reads the struct, a run logs names() / values(), and
/// a restarted agent is given values back (assign()).

#include <Eigen/Core>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <typeinfo>
#include <utility>
#include <vector>

namespace formation {

/// What a state struct's fields() calls for each of its numbers. row / col are -1 for a scalar,
/// (i, -1) for entry i of a vector, (i, j) for a matrix entry; the full name is
/// name, name[i] or name[i][j].
class StateVisitor {
 public:
  virtual ~StateVisitor() = default;
  virtual void number(std::string_view name, int row, int col, double& value) = 0;

  void scalar(std::string_view name, double& value) { number(name, -1, -1, value); }
  /// A flag is logged as 0 or 1; any non-zero value restores true.
  void flag(std::string_view name, bool& value) {
    double d = value ? 1.0 : 0.0;
    number(name, -1, -1, d);
    value = d != 0.0;
  }
  /// Every entry of a fixed or dynamic Eigen vector (column vectors: name[i]).
  template <class Derived>
  void vector(std::string_view name, Eigen::MatrixBase<Derived>& v) {
    for (Eigen::Index i = 0; i < v.size(); ++i) number(name, static_cast<int>(i), -1, v(i));
  }
  /// Every entry of a matrix, column by column (name[row][col]).
  template <class Derived>
  void matrix(std::string_view name, Eigen::MatrixBase<Derived>& m) {
    for (Eigen::Index c = 0; c < m.cols(); ++c)
      for (Eigen::Index r = 0; r < m.rows(); ++r)
        number(name, static_cast<int>(r), static_cast<int>(c), m(r, c));
  }
};

/// A controller's state: empty (a stateless controller) or one State struct with fields().
/// Copying copies the struct.
class ControllerState {
 public:
  ControllerState() = default;
  template <class S>
  static ControllerState of(S state) {
    ControllerState c;
    c.held_ = std::make_unique<Held<S>>(std::move(state));
    return c;
  }
  ControllerState(const ControllerState& o) : held_(o.held_ ? o.held_->clone() : nullptr) {}
  ControllerState& operator=(const ControllerState& o) {
    if (this != &o) held_ = o.held_ ? o.held_->clone() : nullptr;
    return *this;
  }
  ControllerState(ControllerState&&) noexcept = default;
  ControllerState& operator=(ControllerState&&) noexcept = default;

  bool empty() const { return !held_; }
  /// The typed state. Throws std::logic_error if this holds another type (or nothing).
  template <class S>
  S& get() {
    auto* h = dynamic_cast<Held<S>*>(held_.get());
    if (h == nullptr)
      throw std::logic_error(std::string("ControllerState holds no ") + typeid(S).name());
    return h->state;
  }
  template <class S>
  const S& get() const {
    return const_cast<ControllerState*>(this)->get<S>();
  }

  /// The numbers' names in fields() order, each prefixed with `prefix`.
  std::vector<std::string> names(std::string_view prefix = {}) const;
  /// The numbers, in the order of names().
  std::vector<double> values() const;
  void append_values(std::vector<double>& out) const;
  std::size_t size() const;
  /// Sets every number from `values` (as many as size(); fewer or more throws
  /// std::invalid_argument naming both counts).
  void assign(std::span<const double> values);

  /// Runs `v` over the held struct's fields() (nothing when empty).
  void visit(StateVisitor& v) {
    if (held_) held_->visit(v);
  }

 private:
  struct Base {
    virtual ~Base() = default;
    virtual std::unique_ptr<Base> clone() const = 0;
    virtual void visit(StateVisitor& v) = 0;
  };
  template <class S>
  struct Held final : Base {
    explicit Held(S s) : state(std::move(s)) {}
    std::unique_ptr<Base> clone() const override { return std::make_unique<Held>(state); }
    void visit(StateVisitor& v) override { state.fields(v); }
    S state;
  };
  std::unique_ptr<Base> held_;
};

}  // namespace formation

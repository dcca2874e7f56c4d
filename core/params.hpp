#pragma once
/// The parameters of a plant, tracker or trajectory kind, declared once.
///
/// A kind's parameters are a plain struct with default member initialisers and one member
/// function, `void fields(FieldVisitor& v)`, that names each member once with its YAML key,
/// accepted range and meaning:
///
///     struct UnicycleParams {
///       double a_m = 0.1;
///       void fields(FieldVisitor& v) { v.number("a_m", a_m, Bounds::positive(), "..."); }
///     };
///
/// The scenario reader, the resolved-scenario writer, `formation catalog`, configs/README.md
/// and the JSON Schema are each one visitor over that declaration. `Params` carries any such
/// struct through the scenario, typed inside and erased outside.

#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <typeinfo>
#include <utility>
#include <vector>

#include "core/types.hpp"

namespace formation {

/// Closed or half-open range of a number (every entry of a list). +-1e300 means unbounded.
struct Bounds {
  double min = -1e300;
  double max = 1e300;
  bool min_open = false;  // (min, max] instead of [min, max]
  bool max_open = false;
  static Bounds any() { return {}; }
  static Bounds positive() { return {0.0, 1e300, true, false}; }
  static Bounds non_negative() { return {0.0, 1e300, false, false}; }
  static Bounds closed(double lo, double hi) { return {lo, hi, false, false}; }
  static Bounds left_open(double lo, double hi) { return {lo, hi, true, false}; }
  bool contains(double v) const;  // finite and inside
  std::string describe() const;   // "a finite number", "> 0", "in (0, 1]"
};

/// An exogenous signal as configured: constant, sinusoid or seeded random (core/signal.hpp
/// builds it).
struct SignalSpec {
  std::string kind = "constant";  // constant | sinusoid | random
  double offset = 0.0;            // constant value or mean
  double amplitude = 0.0;         // sinusoid
  double frequency_hz = 0.0;      // sinusoid
  double phase_rad = 0.0;         // sinusoid
  double rms = 0.0;               // random: RMS of the oscillating part
  double max_frequency_hz = 1.0;  // random
  long terms = 8;                 // random
};

/// What a parameter struct's fields() calls, once per member, in the order they are written.
/// Every key is unit-suffixed ("m_p_kg", "rate_radps") and the help is one line.
class FieldVisitor {
 public:
  virtual ~FieldVisitor() = default;
  virtual void number(const std::string& key, double& value, const Bounds& bounds,
                      const std::string& help) = 0;
  /// A fixed-length list of numbers, written [a, b, ...]; `parts` point at the entries.
  virtual void numbers(const std::string& key, std::span<double* const> parts, const Bounds& bounds,
                       const std::string& help) = 0;
  /// A whole number (a YAML value with a fractional part is an error).
  virtual void integer(const std::string& key, long& value, const Bounds& bounds,
                       const std::string& help) = 0;
  virtual void flag(const std::string& key, bool& value, const std::string& help) = 0;
  /// A list of at least `min_points` points [x, y] (m); required when the default is empty.
  virtual void points(const std::string& key, std::vector<Vec2>& value, std::size_t min_points,
                      const std::string& help) = 0;
  virtual void signal(const std::string& key, SignalSpec& value, const std::string& help) = 0;
  /// The fields visited until end_group() sit in a map under `key` (which may be left out).
  virtual void begin_group(const std::string& key, const std::string& help) = 0;
  virtual void end_group() = 0;

  // Conveniences over numbers().
  void vec2(const std::string& key, Vec2& v, const Bounds& bounds, const std::string& help);
  void vec3(const std::string& key, Vec3& v, const Bounds& bounds, const std::string& help);
  /// Any fixed-size Eigen vector or std::array of doubles.
  template <class Vector>
  void vector(const std::string& key, Vector& v, const Bounds& bounds, const std::string& help) {
    std::vector<double*> parts;
    for (std::size_t i = 0; i < static_cast<std::size_t>(v.size()); ++i) parts.push_back(&v[i]);
    numbers(key, parts, bounds, help);
  }
};

/// For kinds without parameters.
struct NoParams {
  void fields(FieldVisitor&) {}
};

/// Any parameter struct, held by value (copies copy it).
class Params {
 public:
  Params() : Params(of(NoParams{})) {}
  template <class P>
  static Params of(P value) {
    Params p(nullptr);
    p.held_ = std::make_unique<Held<P>>(std::move(value));
    return p;
  }
  Params(const Params& other) : held_(other.held_->clone()) {}
  Params& operator=(const Params& other) {
    if (this != &other) held_ = other.held_->clone();
    return *this;
  }
  Params(Params&&) noexcept = default;
  Params& operator=(Params&&) noexcept = default;

  /// The struct; throws std::logic_error if it is not a P (a factory given another kind's
  /// parameters).
  template <class P>
  const P& as() const {
    if (const auto* h = dynamic_cast<const Held<P>*>(held_.get())) return h->value;
    throw std::logic_error(std::string("parameters are a ") + held_->type().name() + ", not a " +
                           typeid(P).name());
  }
  template <class P>
  P& as() {
    return const_cast<P&>(std::as_const(*this).as<P>());
  }
  /// Visits the fields (a reader writes them).
  void visit(FieldVisitor& v) { held_->visit(v); }
  /// Visits a copy (for writers and documentation: the held values stay as they are).
  void inspect(FieldVisitor& v) const { held_->clone()->visit(v); }
  /// True if visiting finds no field.
  bool empty() const;
  /// A number or fixed-length list field by key ("a_m", "slip.x" inside a group): its values;
  /// set() replaces them. Both throw std::invalid_argument for an unknown key, a field that is
  /// not numbers, or (set) a wrong count. For tests, sweeps and bindings; factories use as<P>().
  std::vector<double> numbers(const std::string& key) const;
  void set(const std::string& key, const std::vector<double>& values);

 private:
  struct Base {
    virtual ~Base() = default;
    virtual std::unique_ptr<Base> clone() const = 0;
    virtual void visit(FieldVisitor& v) = 0;
    virtual const std::type_info& type() const = 0;
  };
  template <class P>
  struct Held final : Base {
    explicit Held(P v) : value(std::move(v)) {}
    std::unique_ptr<Base> clone() const override { return std::make_unique<Held>(value); }
    void visit(FieldVisitor& v) override { value.fields(v); }
    const std::type_info& type() const override { return typeid(P); }
    P value;
  };
  explicit Params(std::nullptr_t) {}
  std::unique_ptr<Base> held_;
};

}  // namespace formation

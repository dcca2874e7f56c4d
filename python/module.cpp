// The `formation` Python module's compiled part (_formation): scenarios, `formation sim` in
// process with the results as NumPy arrays, the catalogue, plugins, and trackers written in
// Python. python/formation/__init__.py wraps it (and reads run directories into pandas).

#include <pybind11/eigen.h>
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <chrono>
#include <map>
#include <string>
#include <vector>

#include "core/catalog.hpp"
#include "core/control/tracker.hpp"
#include "core/sim/simulator.hpp"
#include "io/controller_state.hpp"
#include "io/run_dir.hpp"
#include "scenario/build.hpp"
#include "scenario/plugins.hpp"
#include "scenario/scenario.hpp"

namespace py = pybind11;
using namespace pybind11::literals;

namespace formation::python {
namespace {

using scenario::Scenario;

// --- Python trackers ------------------------------------------------------------------------

/// A Python tracker's parameters: the numbers it declared, each a YAML key with its default.
struct PyParams {
  std::vector<std::pair<std::string, double>> numbers;
  void fields(FieldVisitor& v) {
    for (auto& [key, value] : numbers)
      v.number(key, value, Bounds::any(), "Python tracker parameter");
  }
};

/// Its state: the numbers initial_state() returned, named by state_names (or s[i]).
struct PyState {
  Eigen::VectorXd values;
  std::vector<std::string> names;
  void fields(StateVisitor& v) {
    for (Eigen::Index i = 0; i < values.size(); ++i) v.scalar(names[i], values(i));
  }
};

/// What a Python tracker's compute(step) gets; `state` is a NumPy view of the tracker's state,
/// which compute advances in place.
struct TrackerStep {
  double t_s = 0.0;
  double dt_s = 0.0;
  Eigen::VectorXd x;
  Vec2 position, velocity, command, reference_p, reference_v, reference_a;
  double heading_rad = 0.0;
  py::array_t<double> state;
};

/// A tracker whose compute() is a Python object's. Calls hold the GIL: `simulate` runs in the
/// calling thread with it held.
class PyTracker final : public StatefulTracker<PyState> {
 public:
  PyTracker(py::object obj, std::string name, bool follows_reference)
      : obj_(std::move(obj)), name_(std::move(name)), follows_(follows_reference) {}
  const char* type_name() const override { return name_.c_str(); }
  bool follows_reference() const override { return follows_; }

  PyState initial() const override {
    PyState s;
    if (py::hasattr(obj_, "initial_state")) {
      const std::vector<double> v = obj_.attr("initial_state")().cast<std::vector<double>>();
      s.values = Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
    }
    if (py::hasattr(obj_, "state_names")) {
      s.names = obj_.attr("state_names").cast<std::vector<std::string>>();
      if (s.names.size() != static_cast<std::size_t>(s.values.size())) {
        throw std::invalid_argument(
            "Python tracker " + name_ + ": " + std::to_string(s.names.size()) +
            " state_names for " + std::to_string(s.values.size()) + " numbers of initial_state()");
      }
    } else {
      for (Eigen::Index i = 0; i < s.values.size(); ++i)
        s.names.push_back("s[" + std::to_string(i) + "]");
    }
    return s;
  }

  PlantInput step(const TrackerInput& in, PyState& s) const override {
    TrackerStep st;
    st.t_s = in.t_s;
    st.dt_s = in.dt_s;
    st.x = *in.x;
    st.position = in.output.position;
    st.velocity = in.output.velocity;
    st.heading_rad = in.output.heading_rad;
    st.command = in.command;
    st.reference_p = in.reference.p;
    st.reference_v = in.reference.v;
    st.reference_a = in.reference.a;
    // A view of the state (no copy): compute() updates it in place.
    st.state =
        py::array_t<double>({s.values.size()}, {sizeof(double)}, s.values.data(), py::none());
    const py::object u = obj_.attr("compute")(py::cast(st, py::return_value_policy::reference));
    const std::vector<double> v = u.cast<std::vector<double>>();
    if (v.empty() || v.size() > static_cast<std::size_t>(kMaxPlantInput)) {
      throw std::invalid_argument("Python tracker " + name_ + ": compute() returned " +
                                  std::to_string(v.size()) + " inputs");
    }
    PlantInput out(static_cast<Eigen::Index>(v.size()));
    for (std::size_t i = 0; i < v.size(); ++i) out(static_cast<Eigen::Index>(i)) = v[i];
    return out;
  }

 private:
  py::object obj_;
  std::string name_;
  bool follows_;
};

/// A kind's parameters as a dict: numbers, lists of numbers, whole numbers, flags; groups as
/// nested dicts (signals and point lists are left out).
class DictVisitor final : public FieldVisitor {
 public:
  py::dict result;
  void number(const std::string& key, double& value, const Bounds&, const std::string&) override {
    top()[py::str(key)] = value;
  }
  void numbers(const std::string& key, std::span<double* const> parts, const Bounds&,
               const std::string&) override {
    py::list l;
    for (double* p : parts) l.append(*p);
    top()[py::str(key)] = l;
  }
  void integer(const std::string& key, long& value, const Bounds&, const std::string&) override {
    top()[py::str(key)] = value;
  }
  void flag(const std::string& key, bool& value, const std::string&) override {
    top()[py::str(key)] = value;
  }
  void points(const std::string&, std::vector<Vec2>&, std::size_t, const std::string&) override {}
  void signal(const std::string&, SignalSpec&, const std::string&) override {}
  void begin_group(const std::string& key, const std::string&) override {
    py::dict d;
    top()[py::str(key)] = d;
    stack_.push_back(d);
  }
  void end_group() override { stack_.pop_back(); }

 private:
  py::dict& top() { return stack_.empty() ? result : stack_.back(); }
  std::vector<py::dict> stack_;
};

py::dict params_dict(const Params& p) {
  DictVisitor v;
  p.inspect(v);
  return v.result;
}

/// register_tracker: a catalogue kind whose factory is a Python callable
/// factory(params: dict, plant: dict) -> tracker object; plant holds the plant's model name
/// ("model") and its configured parameters (use the nominal ones only, as the seeds do).
void register_tracker(const std::string& name, py::object factory,
                      const std::vector<std::string>& plants, bool follows_reference,
                      const std::map<std::string, double>& params, const std::string& summary) {
  if (!py::hasattr(factory, "__call__")) throw std::invalid_argument("factory must be callable");
  PyParams defaults;
  for (const auto& [k, v] : params) defaults.numbers.emplace_back(k, v);
  // The catalogue lives until the process ends, after the interpreter: it must never drop its
  // reference to the factory (a decref without the interpreter would crash at exit).
  PyObject* f = factory.release().ptr();
  Catalog c;
  c.trackers.push_back(typed_tracker_kind<PyParams>(
      name, summary.empty() ? "Python tracker" : summary, plants,
      [f, name, follows_reference](const PyParams& p,
                                   const TrackerContext& ctx) -> std::unique_ptr<Tracker> {
        py::dict d;
        for (const auto& [k, v] : p.numbers) d[py::str(k)] = v;
        py::dict plant = params_dict(ctx.plant_params);
        plant["model"] = ctx.plant.model_name();
        py::object obj = py::reinterpret_borrow<py::object>(f)(d, plant);
        if (!py::hasattr(obj, "compute"))
          throw std::invalid_argument("Python tracker " + name + ": the object has no compute()");
        return std::make_unique<PyTracker>(std::move(obj), name, follows_reference);
      }));
  c.trackers.back().defaults = Params::of(defaults);  // typed_tracker_kind's are PyParams{}
  c.trackers.back().follows_reference = follows_reference;
  extend_catalog(std::move(c), "Python");
}

// --- simulate -------------------------------------------------------------------------------

py::array_t<double> zeros(std::vector<py::ssize_t> shape) {
  py::array_t<double> a(shape);
  std::fill(a.mutable_data(), a.mutable_data() + a.size(), 0.0);
  return a;
}

/// formation sim in process: every step k = 0..steps (the last is the final state, its input
/// never applied), as arrays indexed [step, robot, ...].
py::dict simulate(const Scenario& sc) {
  Simulator sim(scenario::make_sim_setup(sc));
  const long steps = sc.steps();
  const py::ssize_t T = steps + 1;
  const py::ssize_t N = sim.robot_count();
  int inputs = 1;
  for (const RobotSetup& r : sim.setup().robots) inputs = std::max(inputs, r.plant->input_dim());

  py::array_t<double> t({T}), leader = zeros({T, 3}), position = zeros({T, N, 2}),
                              heading = zeros({T, N}), velocity = zeros({T, N, 2}),
                              desired = zeros({T, N, 2}), command = zeros({T, N, 2}),
                              input = zeros({T, N, static_cast<py::ssize_t>(inputs)});
  const char* const metric_names[] = {"formation_rms_m",          "formation_max_m",
                                      "tracking_rms_m",           "tracking_max_m",
                                      "consensus_disagreement_m", "reference_rms_m"};
  std::vector<py::array_t<double>> metrics;
  for (int j = 0; j < 6; ++j) metrics.emplace_back(T);
  auto tv = t.mutable_unchecked<1>();
  auto lv = leader.mutable_unchecked<2>();
  auto pv = position.mutable_unchecked<3>();
  auto hv = heading.mutable_unchecked<2>();
  auto vv = velocity.mutable_unchecked<3>();
  auto dv = desired.mutable_unchecked<3>();
  auto cv = command.mutable_unchecked<3>();
  auto iv = input.mutable_unchecked<3>();
  std::vector<double*> mv;
  for (auto& a : metrics) mv.push_back(a.mutable_data());

  // Controller state (output.controller_state_every > 0): per robot, [sample, number].
  std::vector<long> state_steps;
  std::vector<std::vector<double>> state_values(static_cast<std::size_t>(N));
  std::vector<double> scratch;

  MetricsAccumulator acc(sc.dt_s, static_cast<int>(N));
  for (int i = 0; i < static_cast<int>(N); ++i)
    acc.set_input_max(i, sim.setup().robots[i].input_max);
  std::vector<PlantInput> applied(static_cast<std::size_t>(N));
  const auto start = std::chrono::steady_clock::now();
  for (long k = 0; k <= steps; ++k) {
    const bool final = k == steps;
    const StepRecord& r = final ? sim.final_record() : sim.step();
    tv(k) = r.t_s;
    lv(k, 0) = r.leader.p.x();
    lv(k, 1) = r.leader.p.y();
    lv(k, 2) = r.leader.heading_rad;
    for (py::ssize_t i = 0; i < N; ++i) {
      const RobotRecord& rr = r.robots[i];
      pv(k, i, 0) = rr.output.position.x();
      pv(k, i, 1) = rr.output.position.y();
      hv(k, i) = rr.output.heading_rad;
      vv(k, i, 0) = rr.output.velocity.x();
      vv(k, i, 1) = rr.output.velocity.y();
      dv(k, i, 0) = rr.desired.p.x();
      dv(k, i, 1) = rr.desired.p.y();
      cv(k, i, 0) = rr.command.x();
      cv(k, i, 1) = rr.command.y();
      for (int c = 0; c < inputs; ++c) iv(k, i, c) = c < rr.input.size() ? rr.input(c) : 0.0;
      applied[i] = rr.input;
    }
    const StepMetrics& m = r.metrics;
    const double mvals[] = {m.formation_rms_m, m.formation_max_m,          m.tracking_rms_m,
                            m.tracking_max_m,  m.consensus_disagreement_m, m.reference_rms_m};
    for (std::size_t j = 0; j < mv.size(); ++j) mv[j][k] = mvals[j];
    acc.add(r.t_s, m, final ? std::span<const PlantInput>() : std::span<const PlantInput>(applied));
    if (!final && io::controller_state_due(k, steps, sc.controller_state_every)) {
      state_steps.push_back(k);
      for (py::ssize_t i = 0; i < N; ++i)
        sim.agent_runtime(static_cast<int>(i)).agent().append_state_values(state_values[i]);
    }
    if ((k & 1023) == 0 && PyErr_CheckSignals() != 0) throw py::error_already_set();
  }
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  py::dict out;
  out["t_s"] = t;
  out["leader"] = leader;
  out["position"] = position;
  out["heading_rad"] = heading;
  out["velocity"] = velocity;
  out["desired"] = desired;
  out["command"] = command;
  out["input"] = input;
  py::dict md;
  for (int j = 0; j < 6; ++j) md[metric_names[j]] = metrics[j];
  out["metrics"] = md;
  out["summary_json"] = io::summary_json(acc.summary(), wall);
  py::list input_names, plants, trackers;
  for (const RobotSetup& r : sim.setup().robots) {
    input_names.append(r.plant->input_names());
    plants.append(r.plant->model_name());
  }
  for (py::ssize_t i = 0; i < N; ++i)
    trackers.append(sim.agent_runtime(static_cast<int>(i)).agent().tracker().type_name());
  out["input_names"] = input_names;
  out["plants"] = plants;
  out["trackers"] = trackers;
  // Links as formation sim writes links.csv.
  py::list links;
  for (const io::LinkRow& l : io::link_rows(sim, sc.dt_s)) {
    links.append(py::dict("from"_a = l.from, "to"_a = l.to, "sent"_a = l.sent,
                          "delivered"_a = l.delivered, "dropped"_a = l.dropped,
                          "delayed"_a = l.delayed, "age_mean_s"_a = l.age_mean_s,
                          "age_p50_s"_a = l.age_p50_s, "age_p99_s"_a = l.age_p99_s));
  }
  out["links"] = links;
  if (!state_steps.empty()) {
    py::dict cs;
    cs["step"] =
        py::array_t<long>(static_cast<py::ssize_t>(state_steps.size()), state_steps.data());
    py::list per_robot;
    for (py::ssize_t i = 0; i < N; ++i) {
      const auto names = sim.agent_runtime(static_cast<int>(i)).agent().state_names();
      const auto n = static_cast<py::ssize_t>(names.size());
      const auto rows = static_cast<py::ssize_t>(state_steps.size());
      py::array_t<double> values({rows, n});
      std::copy(state_values[i].begin(), state_values[i].end(), values.mutable_data());
      per_robot.append(py::dict("names"_a = names, "values"_a = values));
    }
    cs["robots"] = per_robot;
    out["controller_state"] = cs;
  }
  return out;
}

}  // namespace
}  // namespace formation::python

PYBIND11_MODULE(_formation, m) {
  using namespace formation;
  using namespace formation::python;
  m.doc() = "Formation: scenarios, formation sim in process, the catalogue, Python trackers";
  static py::exception<scenario::ScenarioError> scenario_error(m, "ScenarioError",
                                                               PyExc_ValueError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const scenario::ScenarioError& e) {
      scenario_error(e.what());
    }
  });

  py::class_<Scenario>(m, "Scenario", "A loaded and validated scenario (formation validate)")
      .def_readonly("file", &Scenario::file)
      .def_readonly("name", &Scenario::name)
      .def_readonly("description", &Scenario::description)
      .def_readonly("seed", &Scenario::seed)
      .def_readonly("dt_s", &Scenario::dt_s)
      .def_readonly("duration_s", &Scenario::duration_s)
      .def_readonly("robot_count", &Scenario::robot_count)
      .def_readonly("plugins", &Scenario::plugins)
      .def_property_readonly("steps", &Scenario::steps)
      .def_property_readonly("trackers",
                             [](const Scenario& s) {
                               std::vector<std::string> out;
                               for (long i = 0; i < s.robot_count; ++i)
                                 out.push_back(s.tracker_of(i).type);
                               return out;
                             })
      .def_property_readonly("plants",
                             [](const Scenario& s) {
                               std::vector<std::string> out;
                               for (long i = 0; i < s.robot_count; ++i)
                                 out.push_back(s.plant_of(i).model);
                               return out;
                             })
      .def("to_yaml", &scenario::to_yaml, "The resolved scenario: every key with its value")
      .def("__repr__", [](const Scenario& s) {
        return "<formation.Scenario '" + s.name + "': " + std::to_string(s.robot_count) +
               " robots, " + std::to_string(s.steps()) + " steps of " + std::to_string(s.dt_s) +
               " s>";
      });

  m.def(
      "load_scenario",
      [](const std::string& file, const std::vector<std::string>& overrides) {
        Scenario sc = scenario::load_scenario(file, overrides);
        (void)scenario::make_sim_setup(sc);  // what the YAML cannot check, as formation validate
        return sc;
      },
      "file"_a, "overrides"_a = std::vector<std::string>{},
      "Reads and validates a scenario file; overrides are --set's key.path=value. Raises "
      "ScenarioError (a ValueError) with file:line:column.");
  m.def(
      "parse_scenario",
      [](const std::string& text, const std::string& file,
         const std::vector<std::string>& overrides) {
        Scenario sc = scenario::parse_scenario(text, file, overrides);
        (void)scenario::make_sim_setup(sc);
        return sc;
      },
      "text"_a, "file"_a = "<string>", "overrides"_a = std::vector<std::string>{},
      "The same from YAML text (file names it in messages; relative plugin paths are "
      "relative to the working directory).");
  m.def("_simulate", &simulate, "scenario"_a);
  m.def("load_plugin", &scenario::load_plugin, "path"_a,
        "Loads a plugin library (core/plugin.hpp) and adds its kinds");
  m.def("register_tracker", &register_tracker, "name"_a, "factory"_a, "plants"_a,
        "follows_reference"_a = true, "params"_a = std::map<std::string, double>{},
        "summary"_a = "");
  m.def("catalog", [] {
    py::dict d;
    auto names = [](const auto& kinds) {
      py::list l;
      for (const auto& k : kinds) l.append(k.name);
      return l;
    };
    d["plants"] = names(plant_kinds());
    d["trackers"] = names(tracker_kinds());
    d["trajectories"] = names(trajectory_kinds());
    d["laws"] = names(consensus_law_kinds());
    d["shapes"] = names(shape_kinds());
    return d;
  });

  py::class_<TrackerStep>(m, "TrackerStep",
                          "What a Python tracker's compute(step) sees at one control step")
      .def_readonly("t_s", &TrackerStep::t_s)
      .def_readonly("dt_s", &TrackerStep::dt_s)
      .def_readonly("x", &TrackerStep::x, "measured plant state")
      .def_readonly("position", &TrackerStep::position)
      .def_readonly("velocity", &TrackerStep::velocity)
      .def_readonly("heading_rad", &TrackerStep::heading_rad)
      .def_readonly("command", &TrackerStep::command, "consensus command u_i")
      .def_readonly("reference_p", &TrackerStep::reference_p)
      .def_readonly("reference_v", &TrackerStep::reference_v)
      .def_readonly("reference_a", &TrackerStep::reference_a)
      .def_readonly("state", &TrackerStep::state,
                    "the tracker's state (NumPy view): advance it in place");
}

#include "scenario/schema.hpp"

#include <nlohmann/json.hpp>
#include <vector>

#include "core/catalog.hpp"

namespace formation::scenario {
namespace {

using nlohmann::json;

constexpr double kUnbounded = 1e299;  // Bounds use +-1e300 for "no bound"

json number(const Bounds& b, const std::string& help = "") {
  json j = {{"type", "number"}};
  if (b.min > -kUnbounded) j[b.min_open ? "exclusiveMinimum" : "minimum"] = b.min;
  if (b.max < kUnbounded) j[b.max_open ? "exclusiveMaximum" : "maximum"] = b.max;
  if (!help.empty()) j["description"] = help;
  return j;
}

json integer(double lo, double hi, const std::string& help = "") {
  json j = number(Bounds::closed(lo, hi), help);
  j["type"] = "integer";
  return j;
}

json text(const std::string& help) { return {{"type", "string"}, {"description", help}}; }
json boolean(const std::string& help) { return {{"type", "boolean"}, {"description", help}}; }

json choice(const std::vector<std::string>& values, const std::string& help) {
  return {{"enum", values}, {"description", help}};
}

json vector_of(std::size_t n, const json& item, const std::string& help = "") {
  json j = {{"type", "array"}, {"items", item}, {"minItems", n}, {"maxItems", n}};
  if (!help.empty()) j["description"] = help;
  return j;
}

json list_of(const json& item, const std::string& help, std::size_t min_items = 0) {
  json j = {{"type", "array"}, {"items", item}, {"description", help}};
  if (min_items > 0) j["minItems"] = min_items;
  return j;
}

/// A closed map: exactly these keys, `required` among them.
json object(json properties, const std::vector<std::string>& required = {},
            const std::string& help = "") {
  json j = {
      {"type", "object"}, {"properties", std::move(properties)}, {"additionalProperties", false}};
  if (!required.empty()) j["required"] = required;
  if (!help.empty()) j["description"] = help;
  return j;
}

json one_of(std::vector<json> branches, const std::string& help = "") {
  json j = {{"oneOf", std::move(branches)}};
  if (!help.empty()) j["description"] = help;
  return j;
}

json point() { return vector_of(2, number(Bounds::any()), "[x, y] (m)"); }

json signal(const std::string& help) {
  const json any = number(Bounds::any());
  const json non_negative = number(Bounds::non_negative());
  return one_of({number(Bounds::any(), "constant"),
                 object({{"kind", {{"const", "constant"}}}, {"value", any}}, {"kind", "value"}),
                 object({{"kind", {{"const", "sinusoid"}}},
                         {"offset", any},
                         {"amplitude", any},
                         {"frequency_hz", non_negative},
                         {"phase_rad", any}},
                        {"kind", "amplitude", "frequency_hz"}),
                 object({{"kind", {{"const", "random"}}},
                         {"offset", any},
                         {"rms", non_negative},
                         {"max_frequency_hz", number(Bounds::left_open(0.0, 1e6))},
                         {"terms", integer(1, 1000)}},
                        {"kind", "rms"})},
                help);
}

/// A kind's parameter declaration as schema properties (a visitor over its fields()).
class SchemaWriter final : public FieldVisitor {
 public:
  explicit SchemaWriter(json& properties) { stack_.push_back({&properties, {}}); }

  void number(const std::string& key, double& value, const Bounds& b,
              const std::string& help) override {
    json j = scenario::number(b, help);
    j["default"] = value;
    add(key, j);
  }
  void numbers(const std::string& key, std::span<double* const> parts, const Bounds& b,
               const std::string& help) override {
    json j = vector_of(parts.size(), scenario::number(b), help);
    json d = json::array();
    for (const double* p : parts) d.push_back(*p);
    j["default"] = d;
    add(key, j);
  }
  void integer(const std::string& key, long& value, const Bounds& b,
               const std::string& help) override {
    json j = scenario::number(b, help);
    j["type"] = "integer";
    j["default"] = value;
    add(key, j);
  }
  void flag(const std::string& key, bool& value, const std::string& help) override {
    json j = boolean(help);
    j["default"] = value;
    add(key, j);
  }
  void points(const std::string& key, std::vector<Vec2>& value, std::size_t min_points,
              const std::string& help) override {
    add(key, list_of(point(), help, min_points), value.empty());
  }
  void signal(const std::string& key, SignalSpec&, const std::string& help) override {
    add(key, scenario::signal(help));
  }
  void begin_group(const std::string& key, const std::string& help) override {
    json group = object(json::object(), {}, help);
    add(key, group);
    json& added = (*stack_.back().properties)[key];
    stack_.push_back({&added["properties"], {}, &added});
  }
  void end_group() override {
    Level done = stack_.back();
    stack_.pop_back();
    if (!done.required.empty()) (*done.object)["required"] = done.required;
  }

  std::vector<std::string> required() const { return stack_.front().required; }

 private:
  struct Level {
    json* properties;
    std::vector<std::string> required;
    json* object = nullptr;
  };
  void add(const std::string& key, json j, bool required = false) {
    (*stack_.back().properties)[key] = std::move(j);
    if (required) stack_.back().required.push_back(key);
  }
  std::vector<Level> stack_;
};

/// One branch of a kind's map: `discriminator: name` plus the kind's own keys and `common`.
json kind_branch(const std::string& discriminator, const std::string& name,
                 const std::string& summary, const Params& defaults, json common,
                 bool discriminator_required = true) {
  json properties = std::move(common);
  properties[discriminator] = {{"const", name}, {"description", summary}};
  SchemaWriter writer(properties);
  defaults.inspect(writer);
  std::vector<std::string> required = writer.required();
  if (discriminator_required) required.insert(required.begin(), discriminator);
  json j = object(std::move(properties), required);
  j["title"] = name;
  return j;
}

json plant() {
  std::vector<json> kinds;
  for (const PlantKind& k : plant_kinds()) {
    const json common = {{"input_max", one_of({number(Bounds::left_open(0.0, 1e12)),
                                               {{"type", "array"},
                                                {"items", number(Bounds::left_open(0.0, 1e12))},
                                                {"maxItems", kMaxPlantInput}}},
                                              "actuator limits |u_j| <= input_max_j in the plant's "
                                              "input units: one number for every input, "
                                              "one per input, or [] (none)")}};
    kinds.push_back(kind_branch("model", k.name, k.summary, k.defaults, common));
  }
  return one_of(kinds, "the robot model and its parameters");
}

json tracker() {
  std::vector<std::string> names;
  std::vector<json> kinds;
  for (const TrackerKind& k : tracker_kinds()) {
    names.push_back(k.name);
    kinds.push_back(kind_branch("type", k.name, k.summary, k.defaults, json::object()));
  }
  kinds.insert(kinds.begin(), choice(names, "a tracker by name, with its default parameters"));
  return one_of(kinds, "a tracker that drives the plant: a name, or {type: name, <its keys>}");
}

json formation() {
  std::vector<json> kinds;
  for (const ShapeKind& k : shape_kinds()) {
    json common = {{"rotate_with_leader", boolean("offsets turn with the leader's heading")}};
    kinds.push_back(kind_branch("shape", k.name, k.summary, k.defaults, common));
  }
  return one_of(kinds, "the formation's shape, seed 000 eq. (39)");
}

json leader() {
  std::vector<json> kinds;
  for (const TrajectoryKind& k : trajectory_kinds()) {
    json common = {{"initial_heading_rad",
                    number(Bounds::any(), "the leader's heading before it moves (rad)")}};
    kinds.push_back(kind_branch("trajectory", k.name, k.summary, k.defaults, common));
  }
  return one_of(kinds, "the virtual leader's trajectory");
}

json consensus() {
  std::vector<json> kinds;
  for (const ConsensusLawKind& k : consensus_law_kinds()) {
    json common = {
        {"order", choice({"single", "double"}, "what every robot's plant and tracker need")},
        {"kp", number(Bounds::non_negative(), "leader (pinning) gain of pinned robots")},
        {"kv", number(Bounds::non_negative(), "velocity damping (1/s), double only")},
        {"acceleration_feedforward", boolean("double only: adds p_i^d'' to eq. 31")},
        {"reference_start", choice({"robot", "desired"},
                                   "double only: where a reference tracker's virtual "
                                   "double integrator starts")},
        {"reference",
         choice({"filtered", "raw"},
                "double only: a reference tracker follows the virtual double integrator "
                "(filtered, rounds corners) or its slot on the leader's path as given (raw)")}};
    kinds.push_back(kind_branch("law", k.name, k.summary, k.defaults, common, k.name != "linear"));
  }
  return one_of(kinds, "the consensus law (default linear) and its gains");
}

json link_fault_properties() {
  const json prob = number(Bounds::closed(0.0, 1.0));
  return {{"delay_s", number(Bounds::closed(0.0, 3600.0), "constant delay (s)")},
          {"jitter", choice({"none", "uniform", "normal", "exponential"}, "delay jitter model")},
          {"jitter_s", number(Bounds::closed(0.0, 3600.0), "jitter scale (s)")},
          {"loss", choice({"none", "bernoulli", "gilbert_elliott"}, "loss model")},
          {"loss_p", prob},
          {"ge_p_fail", prob},
          {"ge_p_recover", prob},
          {"ge_loss_good", prob},
          {"ge_loss_bad", prob},
          {"reorder", boolean("deliver in arrival order (else in order sent)")},
          {"outages", list_of(object({{"start_s", number(Bounds::non_negative())},
                                      {"end_s", number(Bounds::non_negative())}},
                                     {"start_s", "end_s"}),
                              "windows in which the link delivers nothing")}};
}

json network() {
  const std::vector<std::string> kinds = {"neighbour", "leader", "plant", "command"};
  json properties = link_fault_properties();
  properties["applies_to"] = one_of({{{"const", "all"}}, list_of(choice(kinds, "link kind"), "")},
                                    "links the defaults apply to");
  properties["symmetric_delay"] = boolean(
      "pair a delayed neighbour error with the own error "
      "of the same step");
  properties["symmetric_links"] = boolean("one fault draw for both directions of a link");
  properties["on_loss"] = choice({"hold", "drop"}, "what a lost neighbour sample leaves");
  json link = link_fault_properties();
  link["kind"] = choice(kinds, "link kind (default neighbour)");
  link["from"] = integer(0, 1e9, "sending robot (neighbour links)");
  link["to"] = integer(0, 1e9, "receiving robot");
  properties["links"] = list_of(object(link, {"to"}), "per-link overrides");
  properties["partitions"] =
      list_of(object({{"robots", list_of(integer(0, 1e9), "robot indices", 1)},
                      {"start_s", number(Bounds::non_negative())},
                      {"end_s", number(Bounds::non_negative())}},
                     {"robots", "start_s", "end_s"}),
              "groups cut off from the others during [start_s, end_s]");
  return object(properties, {}, "link delay / loss models; {} = perfect links");
}

json faults() {
  const json at = number(Bounds::non_negative(), "time of the event (s)");
  const json process = {{"type", "string"}, {"pattern", "^(agent|plant)[0-9]+$"}};
  const json end = integer(-1, 1e9, "robot (-1: every robot)");
  json link_change = {
      {"at_s", at},
      {"link", one_of({{{"const", "all"}},
                       object({{"kind", choice({"neighbour", "leader", "plant", "command", "all"},
                                               "link kind")},
                               {"from", end},
                               {"to", end}})})},
      {"clear", boolean("make the link perfect first")},
      {"delay_s", number(Bounds::closed(0.0, 3600.0))},
      {"jitter_s", number(Bounds::closed(0.0, 3600.0))},
      {"loss_p", number(Bounds::closed(0.0, 1.0))},
      {"down", boolean("take the link down (true) or bring it up")}};
  return list_of(one_of({object({{"at_s", at}, {"kill", process}}, {"at_s", "kill"}),
                         object({{"at_s", at},
                                 {"restart", process},
                                 {"restore_state",
                                  boolean("a restarted agent starts from its last logged state")}},
                                {"at_s", "restart"}),
                         object(link_change, {"at_s", "link"})}),
                 "scheduled link changes and process kills / restarts");
}

json robots() {
  const json pose = object({{"x", number(Bounds::any())},
                            {"y", number(Bounds::any())},
                            {"theta", number(Bounds::any(), "heading (rad)")}},
                           {"x", "y"});
  const json layout = object({{"layout", choice({"circle", "line"}, "")},
                              {"centre_m", vector_of(2, number(Bounds::any()))},
                              {"heading_rad", number(Bounds::any())},
                              {"radius_m", number(Bounds::positive())},
                              {"spacing_m", number(Bounds::positive())}},
                             {"layout"});
  auto channels = [](const char* what) {
    return object(
        {{"position_m",
          number(Bounds::closed(0.0, 1e3), std::string(what) + " of `_m` state entries (m)")},
         {"angle_rad",
          number(Bounds::closed(0.0, 10.0), std::string(what) + " of `_rad` entries (rad)")},
         {"velocity_mps",
          number(Bounds::closed(0.0, 1e3), std::string(what) + " of `_mps` entries (m/s)")},
         {"angular_velocity_radps",
          number(Bounds::closed(0.0, 1e3), std::string(what) + " of `_radps` entries (rad/s)")}},
        {});
  };
  return object(
      {{"count", integer(1, 1000, "number of robots")},
       {"plant", plant()},
       {"tracker", tracker()},
       {"sensors", object({{"noise", channels("Gaussian noise standard deviation")},
                           {"quantization", channels("quantisation step, 0 = none")}},
                          {})},
       {"per_robot",
        list_of(object({{"robot", integer(0, 999)}, {"plant", plant()}, {"tracker", tracker()}},
                       {"robot"}),
                "robots with their own plant and/or tracker")},
       {"initial", one_of({list_of(pose, "one pose per robot"), layout}, "initial poses")}},
      {"count", "plant", "initial"});
}

}  // namespace

std::string scenario_schema() {
  json top = object(
      {{"name", text("run directory prefix, manifest")},
       {"description", text("free text")},
       {"plugins", list_of({{"type", "string"}},
                           "shared libraries that add kinds (core/plugin.hpp), relative to "
                           "the scenario file")},
       {"seed", integer(0, 9007199254740992.0, "seed of every random draw")},
       {"time", object({{"dt_s", number(Bounds::left_open(0.0, 10.0), "control period (s)")},
                        {"duration_s", number(Bounds::left_open(0.0, 1e7), "(s)")},
                        {"substeps", integer(1, 10000, "RK4 substeps per control period")}},
                       {"duration_s"})},
       {"robots", robots()},
       {"graph",
        object({{"topology", choice({"complete", "ring", "path", "star", "explicit"}, "")},
                {"directed", boolean("")},
                {"adjacency", list_of(list_of(number(Bounds::non_negative()), "a row of weights"),
                                      "topology explicit: n x n weights a_ij (i hears j)")},
                {"pinned", one_of({{{"const", "all"}}, list_of(integer(0, 1e9), "", 1)},
                                  "robots that hear the leader")}},
               {"topology"})},
       {"formation", formation()},
       {"leader", leader()},
       {"consensus", consensus()},
       {"network", network()},
       {"faults", faults()},
       {"realtime", object({{"stale_timeout_s", number(Bounds::left_open(0.0, 3600.0))},
                            {"stale_neighbour", choice({"hold", "drop", "halt"}, "")}})},
       {"dds", object({{"naming", choice({"formation", "ros2"},
                                         "ros2: ROS 2's topic (rt/...) and type names, unkeyed, "
                                         "no partition (formation run)")}})},
       {"hosts",
        list_of(object({{"name", text("the host's name")},
                        {"address", text("its IPv4 address on the run's network")},
                        {"runs", list_of(text("launcher, monitor, leader, plants, agents, robots, "
                                              "plant<i>, agent<i> or robot<i>"),
                                         "the processes it runs", 1)}},
                       {"name", "address", "runs"}),
                "formation run on several hosts (UDP, unicast discovery): every process on one "
                "host",
                1)},
       {"security",
        object({{"enabled", boolean("DDS Security on every participant of formation run")},
                {"dir", text("the directory `formation certs DIR` made (relative: to the "
                             "scenario file's directory)")}})},
       {"output", object({{"dir", text("where run directories go")},
                          {"every", integer(1, 1e9, "write every n-th step")},
                          {"controller_state_every",
                           integer(0, 1e9, "controller_state.csv every n-th step (0: none)")},
                          {"plant_state_every",
                           integer(0, 1e9,
                                   "plant_state.csv (full plant state, applied input) every "
                                   "n-th step (0: none)")}})}},
      {"time", "robots", "graph", "formation", "leader"});
  top["$schema"] = "https://json-schema.org/draft/2020-12/schema";
  top["title"] = "Formation scenario";
  return top.dump(2) + "\n";
}

}  // namespace formation::scenario

#include "scenario/scenario.hpp"

#include <arpa/inet.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>

#include "core/catalog.hpp"
#include "core/graph.hpp"
#include "scenario/param_io.hpp"
#include "scenario/plugins.hpp"

namespace formation::scenario {

namespace {

template <class Kinds>
std::vector<std::string> names_of(const Kinds& kinds) {
  std::vector<std::string> names;
  for (const auto& k : kinds) names.push_back(k.name);
  return names;
}
const std::vector<std::string> kTopologies = {"complete", "ring", "path", "star", "explicit"};

/// The trackers that can drive a plant model, the first being its default.
std::vector<std::string> trackers_for(const std::string& model) {
  std::vector<std::string> out;
  for (const TrackerKind& t : tracker_kinds()) {
    if (drives(t, model)) out.push_back(t.name);
  }
  return out;
}

std::string join(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

/// The consensus order a robot needs (both kinds exist: the reader chose them).
ConsensusOrder required_order(const PlantConfig& plant, const TrackerConfig& tracker) {
  return formation::required_order(*find_plant_kind(plant.model), *find_tracker_kind(tracker.type));
}

PlantConfig read_plant(MapReader& p) {
  PlantConfig pc;
  pc.model = p.choice("model", names_of(plant_kinds()));
  if (p.has("input_max")) {
    const YAML::Node n = p.node("input_max");
    const std::string path = p.path_of("input_max");
    const Range positive = Range::left_open(0.0, 1e12);
    if (n.IsScalar()) {
      pc.input_max.push_back(read_number(n, path, *p.source(), positive));
    } else if (n.IsSequence() &&
               n.size() <= static_cast<std::size_t>(kMaxPlantInput)) {  // [] = none
      for (std::size_t j = 0; j < n.size(); ++j) {
        pc.input_max.push_back(
            read_number(n[j], path + "." + std::to_string(j), *p.source(), positive));
      }
    } else {
      p.fail("input_max",
             "a number (every input), a list of one number per input, or [] (no limit)");
    }
  }
  pc.params = find_plant_kind(pc.model)->defaults;
  read_params(p, pc.params);
  if (pc.input_max.size() > 1) {
    // One number per input: the count is the plant's (a plant that cannot be built with these
    // parameters is reported where the run builds it).
    std::unique_ptr<Plant> plant;
    try {
      plant = find_plant_kind(pc.model)->make(PlantContext{pc.params});
    } catch (const std::exception&) {
    }
    if (plant && static_cast<int>(pc.input_max.size()) != plant->input_dim()) {
      p.fail("input_max", "a number (every input), a list of " +
                              std::to_string(plant->input_dim()) + " (plant " + pc.model +
                              "'s inputs), or [] (no limit)");
    }
  }
  p.finish();
  return pc;
}

/// `key: name` or `key: {type: name, <parameters>}`; absent: the plant's default tracker. A
/// catalogue tracker given by name (or by default) gets its parameters' defaults.
TrackerConfig read_tracker(MapReader& parent, const std::string& key, const PlantConfig& plant) {
  TrackerConfig t;
  const std::vector<std::string> fits = trackers_for(plant.model);
  std::optional<MapReader> m;
  if (!parent.has(key)) {
    parent.node(key);
    t.type = fits.empty() ? "" : fits.front();
  } else if (parent.node(key).IsScalar()) {
    t.type = parent.choice(key, names_of(tracker_kinds()));
  } else {
    m.emplace(parent.map(key));
    t.type = m->choice("type", names_of(tracker_kinds()));
  }
  const TrackerKind* kind = find_tracker_kind(t.type);
  if (kind == nullptr || !drives(*kind, plant.model)) {
    parent.fail(key, "tracker " + t.type + " cannot drive plant model " + plant.model +
                         "; trackers for it: " + join(fits));
  }
  t.params = kind->defaults;
  if (m) {
    read_params(*m, t.params);
    m->finish();
  }
  return t;
}

void read_robot_overrides(MapReader& robots, Scenario& sc) {
  if (!robots.has("per_robot")) {
    robots.node("per_robot");
    return;
  }
  const YAML::Node list = robots.node("per_robot");
  const std::string path = robots.path_of("per_robot");
  if (!list.IsSequence()) fail_at(list, path, *robots.source(), "expected a list of {robot, plant, tracker}");
  for (std::size_t i = 0; i < list.size(); ++i) {
    MapReader m(list[i], path + "." + std::to_string(i), robots.source());
    RobotOverride o;
    o.robot = m.integer("robot", Range::closed(0, static_cast<double>(sc.robot_count - 1)));
    for (const RobotOverride& earlier : sc.per_robot) {
      if (earlier.robot == o.robot) m.fail("robot", "robot " + std::to_string(o.robot) + " is listed twice");
    }
    if (m.has("plant")) {
      MapReader p = m.map("plant");
      o.plant = read_plant(p);
    }
    const PlantConfig& plant = o.plant ? *o.plant : sc.plant;
    if (m.has("tracker") || o.plant) o.tracker = read_tracker(m, "tracker", plant);
    if (!o.plant && !o.tracker) m.fail("robot", "give a plant, a tracker or both for this robot");
    m.finish();
    sc.per_robot.push_back(std::move(o));
  }
}

void read_initial(MapReader& robots, Scenario& sc) {
  const std::string path = robots.path_of("initial");
  if (!robots.has("initial")) robots.fail("initial", "required key is missing (a list of poses or a layout map)");
  const YAML::Node n = robots.node("initial");
  const auto& src = robots.source();
  if (n.IsSequence()) {
    sc.initial_layout = "list";
    if (static_cast<long>(n.size()) != sc.robot_count) {
      fail_at(n, path, *src,
              "expected " + std::to_string(sc.robot_count) + " poses (robots.count), got " +
                  std::to_string(n.size()));
    }
    for (std::size_t i = 0; i < n.size(); ++i) {
      MapReader m(n[i], path + "." + std::to_string(i), src);
      Pose2 pose;
      pose.x = m.number("x", Range::any());
      pose.y = m.number("y", Range::any());
      pose.theta = m.number("theta", 0.0, Range::any());
      m.finish();
      sc.initial_poses.push_back(pose);
    }
    return;
  }
  MapReader m(n, path, src);
  sc.initial_layout = m.choice("layout", {"circle", "line"});
  const auto c = m.numbers("centre_m", 2, {0.0, 0.0}, Range::any());
  sc.initial_centre_m = Vec2(c[0], c[1]);
  sc.initial_heading_rad = m.number("heading_rad", 0.0, Range::any());
  if (sc.initial_layout == "circle") {
    sc.initial_radius_m = m.number("radius_m", Range::positive());
  } else {
    sc.initial_spacing_m = m.number("spacing_m", Range::positive());
  }
  m.finish();
  for (long i = 0; i < sc.robot_count; ++i) {
    Pose2 pose;
    if (sc.initial_layout == "circle") {
      const double phi = 2.0 * kPi * static_cast<double>(i) / static_cast<double>(sc.robot_count);
      pose.x = sc.initial_centre_m.x() + sc.initial_radius_m * std::cos(phi);
      pose.y = sc.initial_centre_m.y() + sc.initial_radius_m * std::sin(phi);
    } else {
      pose.x = sc.initial_centre_m.x();
      pose.y = sc.initial_centre_m.y() +
               sc.initial_spacing_m * (static_cast<double>(i) - 0.5 * (sc.robot_count - 1));
    }
    pose.theta = sc.initial_heading_rad;
    sc.initial_poses.push_back(pose);
  }
}

void read_graph(MapReader& root, Scenario& sc) {
  MapReader g = root.map("graph");
  sc.topology = g.choice("topology", kTopologies);
  sc.directed = g.boolean("directed", false);
  const long n = sc.robot_count;
  if (sc.topology == "explicit") {
    const YAML::Node a = g.node("adjacency");
    const std::string path = g.path_of("adjacency");
    if (!a.IsDefined()) g.fail("adjacency", "required with topology: explicit (an n x n list of lists)");
    if (!a.IsSequence() || static_cast<long>(a.size()) != n) {
      fail_at(a, path, *g.source(), "expected " + std::to_string(n) + " rows (robots.count)");
    }
    sc.adjacency = Eigen::MatrixXd::Zero(n, n);
    for (long i = 0; i < n; ++i) {
      const YAML::Node row = a[i];
      const std::string rp = path + "." + std::to_string(i);
      if (!row.IsSequence() || static_cast<long>(row.size()) != n) {
        fail_at(row, rp, *g.source(), "expected a row of " + std::to_string(n) + " weights");
      }
      for (long j = 0; j < n; ++j) {
        const double w =
            read_number(row[j], rp + "." + std::to_string(j), *g.source(), Range::non_negative());
        if (i == j && w != 0.0) {
          fail_at(row[j], rp + "." + std::to_string(j), *g.source(), "the diagonal must be 0 (no self-loops)");
        }
        sc.adjacency(i, j) = w;
      }
    }
    if (!sc.directed && !is_symmetric(sc.adjacency)) {
      fail_at(a, path, *g.source(), "not symmetric; set graph.directed: true for a directed graph");
    }
  } else {
    sc.adjacency = make_adjacency(parse_topology(sc.topology), static_cast<int>(n), sc.directed);
  }
  if (g.has("pinned")) {
    const YAML::Node p = g.node("pinned");
    const std::string path = g.path_of("pinned");
    if (p.IsScalar() && p.Scalar() == "all") {
      sc.pinned_all = true;
    } else {
      if (!p.IsSequence() || p.size() == 0) {
        fail_at(p, path, *g.source(), "expected 'all' or a non-empty list of robot indices");
      }
      sc.pinned_all = false;
      for (std::size_t k = 0; k < p.size(); ++k) {
        const double v = read_number(p[k], path + "." + std::to_string(k), *g.source(),
                                     Range::closed(0, static_cast<double>(n - 1)));
        if (std::floor(v) != v) fail_at(p[k], path, *g.source(), "expected robot indices");
        sc.pinned.push_back(static_cast<long>(v));
      }
    }
  } else {
    g.node("pinned");
  }
  g.finish();
}

void read_formation(MapReader& root, Scenario& sc) {
  MapReader f = root.map("formation");
  sc.shape = f.choice("shape", names_of(shape_kinds()));
  sc.rotate_with_leader = f.boolean("rotate_with_leader", true);
  const ShapeKind& kind = *find_shape_kind(sc.shape);
  sc.shape_params = kind.defaults;
  read_params(f, sc.shape_params);
  try {
    sc.offsets = kind.make(sc.shape_params, static_cast<int>(sc.robot_count));
  } catch (const std::invalid_argument& e) {
    f.fail(f.has("offsets") ? "offsets" : "shape", e.what());
  }
  f.finish();
}

void read_leader(MapReader& root, Scenario& sc) {
  MapReader l = root.map("leader");
  LeaderConfig& c = sc.leader;
  c.trajectory = l.choice("trajectory", names_of(trajectory_kinds()));
  c.params = find_trajectory_kind(c.trajectory)->defaults;
  read_params(l, c.params);
  c.initial_heading_rad = l.number("initial_heading_rad", 0.0, Range::any());
  l.finish();
}

/// plugins: a list of shared-library paths (relative ones are relative to the scenario file),
/// each loaded into the catalogue here. Returns the absolute paths.
std::vector<std::string> read_plugins(MapReader& top, const std::string& file) {
  std::vector<std::string> paths;
  if (!top.has("plugins")) return paths;
  const YAML::Node list = top.node("plugins");
  const std::string path = top.path_of("plugins");
  if (!list.IsSequence()) fail_at(list, path, *top.source(), "must be a list of plugin files");
  namespace fs = std::filesystem;
  const fs::path base = fs::path(file).parent_path();
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string at = path + "." + std::to_string(i);
    if (!list[i].IsScalar() || list[i].Scalar().empty()) {
      fail_at(list[i], at, *top.source(), "must be the path of a plugin file");
    }
    fs::path p = list[i].Scalar();
    if (p.is_relative()) p = base / p;
    std::error_code ec;
    const fs::path absolute = fs::canonical(p, ec);
    if (ec) fail_at(list[i], at, *top.source(), "no plugin file " + p.string());
    try {
      load_plugin(absolute.string());
    } catch (const std::runtime_error& e) {
      fail_at(list[i], at, *top.source(), e.what());
    }
    paths.push_back(absolute.string());
  }
  return paths;
}

void read_consensus(MapReader& root, Scenario& sc) {
  MapReader c = root.map("consensus", true);
  const ConsensusOrder needed = required_order(sc.plant_of(0), sc.tracker_of(0));
  const std::string order = c.choice("order", consensus_order_name(needed), {"single", "double"});
  sc.consensus.order = parse_consensus_order(order);
  for (long i = 0; i < sc.robot_count; ++i) {
    const PlantConfig& plant = sc.plant_of(i);
    const TrackerConfig& tracker = sc.tracker_of(i);
    if (required_order(plant, tracker) != sc.consensus.order) {
      c.fail("order", "robot " + std::to_string(i) + " (plant " + plant.model + ", tracker " +
                          tracker.type + ") needs consensus.order: " +
                          consensus_order_name(required_order(plant, tracker)) + ", got " + order);
    }
  }
  sc.consensus_law = c.choice("law", "linear", names_of(consensus_law_kinds()));
  const ConsensusLawKind& law = *find_consensus_law_kind(sc.consensus_law);
  if (std::find(law.orders.begin(), law.orders.end(), sc.consensus.order) == law.orders.end()) {
    c.fail("law", "consensus law " + law.name + " does not implement consensus.order: " + order);
  }
  sc.consensus_law_params = law.defaults;
  read_params(c, sc.consensus_law_params);
  sc.consensus.kp = c.number("kp", 1.0, Range::non_negative());
  if (sc.consensus.order == ConsensusOrder::kSingle) {
    for (const char* k : {"kv", "acceleration_feedforward", "reference_start", "reference"}) {
      if (c.has(k)) c.fail(k, "only used with consensus.order: double (this plant runs single-integrator consensus)");
    }
  }
  if (sc.consensus.order == ConsensusOrder::kDouble) {
    sc.consensus.kv = c.number("kv", 2.0, Range::non_negative());
    sc.consensus.acceleration_feedforward = c.boolean("acceleration_feedforward", true);
    sc.consensus.reference_start =
        parse_reference_start(c.choice("reference_start", "robot", {"robot", "desired"}));
    sc.consensus.reference =
        parse_reference_mode(c.choice("reference", "filtered", {"filtered", "raw"}));
  }
  c.finish();
}

LinkFaultConfig read_link_fault(MapReader& m, const LinkFaultConfig& base) {
  LinkFaultConfig f = base;
  f.delay_s = m.number("delay_s", base.delay_s, Range::closed(0.0, 3600.0));
  f.jitter = m.choice("jitter", base.jitter, {"none", "uniform", "normal", "exponential"});
  f.jitter_s = m.number("jitter_s", base.jitter_s, Range::closed(0.0, 3600.0));
  f.loss = m.choice("loss", base.loss, {"none", "bernoulli", "gilbert_elliott"});
  const Range prob = Range::closed(0.0, 1.0);
  f.loss_p = m.number("loss_p", base.loss_p, prob);
  f.ge_p_fail = m.number("ge_p_fail", base.ge_p_fail, prob);
  f.ge_p_recover = m.number("ge_p_recover", base.ge_p_recover, prob);
  f.ge_loss_good = m.number("ge_loss_good", base.ge_loss_good, prob);
  f.ge_loss_bad = m.number("ge_loss_bad", base.ge_loss_bad, prob);
  f.reorder = m.boolean("reorder", base.reorder);
  if (m.has("outages")) {
    const YAML::Node o = m.node("outages");
    const std::string path = m.path_of("outages");
    if (!o.IsSequence()) fail_at(o, path, *m.source(), "expected a list of {start_s, end_s}");
    f.outages.clear();
    for (std::size_t i = 0; i < o.size(); ++i) {
      MapReader w(o[i], path + "." + std::to_string(i), m.source());
      TimeWindow tw;
      tw.start_s = w.number("start_s", Range::non_negative());
      tw.end_s = w.number("end_s", Range::non_negative());
      if (tw.end_s < tw.start_s) w.fail("end_s", "must be >= start_s");
      w.finish();
      f.outages.push_back(tw);
    }
  } else {
    m.node("outages");
  }
  return f;
}

void read_network(MapReader& root, Scenario& sc) {
  MapReader m = root.map("network", true);
  NetworkConfig& net = sc.network;
  net.defaults = read_link_fault(m, LinkFaultConfig{});
  if (m.has("applies_to")) {
    const YAML::Node a = m.node("applies_to");
    const std::string path = m.path_of("applies_to");
    net.applies_to.clear();
    if (a.IsScalar() && a.Scalar() == "all") {
      net.applies_to = {"neighbour", "leader", "plant", "command"};
    } else {
      if (!a.IsSequence()) fail_at(a, path, *m.source(), "expected 'all' or a list of neighbour, leader, plant, command");
      for (std::size_t i = 0; i < a.size(); ++i) {
        const std::string k = a[i].IsScalar() ? a[i].Scalar() : "";
        if (k != "neighbour" && k != "leader" && k != "plant" && k != "command") {
          fail_at(a[i], path + "." + std::to_string(i), *m.source(),
                  "unknown link kind '" + k + "': expected neighbour, leader, plant or command");
        }
        net.applies_to.push_back(k);
      }
    }
  } else {
    m.node("applies_to");
  }
  net.symmetric_delay = m.boolean("symmetric_delay", false);
  net.symmetric_links = m.boolean("symmetric_links", false);
  if (net.symmetric_links && sc.directed) {
    m.fail("symmetric_links", "needs an undirected graph (graph.directed: false)");
  }
  net.on_loss = m.choice("on_loss", "hold", {"hold", "drop"});
  const long n = sc.robot_count;
  if (m.has("links")) {
    const YAML::Node l = m.node("links");
    const std::string path = m.path_of("links");
    if (!l.IsSequence()) fail_at(l, path, *m.source(), "expected a list of link overrides");
    for (std::size_t i = 0; i < l.size(); ++i) {
      MapReader lm(l[i], path + "." + std::to_string(i), m.source());
      LinkOverride o;
      o.kind = lm.choice("kind", "neighbour", {"neighbour", "leader", "plant", "command"});
      const Range robot = Range::closed(0, static_cast<double>(n - 1));
      if (o.kind == "neighbour") o.from = lm.integer("from", robot);
      o.to = lm.integer("to", robot);
      if (o.kind == "neighbour" && sc.adjacency(o.to, o.from) == 0.0) {
        lm.fail("from", "robot " + std::to_string(o.to) + " does not hear robot " + std::to_string(o.from) +
                            " (a_" + std::to_string(o.to) + std::to_string(o.from) + " = 0): no such link");
      }
      o.fault = read_link_fault(lm, LinkFaultConfig{});
      lm.finish();
      net.links.push_back(o);
    }
  } else {
    m.node("links");
  }
  if (m.has("partitions")) {
    const YAML::Node p = m.node("partitions");
    const std::string path = m.path_of("partitions");
    if (!p.IsSequence()) fail_at(p, path, *m.source(), "expected a list of {robots, start_s, end_s}");
    for (std::size_t i = 0; i < p.size(); ++i) {
      MapReader pm(p[i], path + "." + std::to_string(i), m.source());
      Partition part;
      const YAML::Node r = pm.node("robots");
      if (!r.IsSequence() || r.size() == 0) pm.fail("robots", "expected a non-empty list of robot indices");
      for (std::size_t k = 0; k < r.size(); ++k) {
        const std::string rp = pm.path_of("robots") + "." + std::to_string(k);
        const double v = read_number(r[k], rp, *m.source(), Range::closed(0, static_cast<double>(n - 1)));
        if (std::floor(v) != v) fail_at(r[k], rp, *m.source(), "expected a robot index (an integer)");
        part.robots.push_back(static_cast<long>(v));
      }
      part.start_s = pm.number("start_s", Range::non_negative());
      part.end_s = pm.number("end_s", Range::non_negative());
      if (part.end_s < part.start_s) pm.fail("end_s", "must be >= start_s");
      pm.finish();
      net.partitions.push_back(part);
    }
  } else {
    m.node("partitions");
  }
  m.finish();
  try {
    validate_link_config(net.defaults.to_link_config());
  } catch (const std::invalid_argument& e) {
    throw ScenarioError(sc.file + ": network: " + e.what());
  }
}

/// hosts: a list of {name, address, runs}; every process placed on exactly one host.
void read_hosts(MapReader& root, Scenario& sc) {
  if (!root.has("hosts")) {
    root.node("hosts");
    return;
  }
  const YAML::Node list = root.node("hosts");
  const std::string path = root.path_of("hosts");
  if (!list.IsSequence() || list.size() == 0) {
    fail_at(list, path, *root.source(), "expected a list of hosts {name, address, runs}");
  }
  const long n = sc.robot_count;
  std::map<std::string, std::string> placed;  // process -> host
  auto place = [&](MapReader& m, const std::string& host, const std::string& process) {
    auto [it, fresh] = placed.emplace(process, host);
    if (!fresh)
      m.fail("runs", process + " is placed twice (hosts " + it->second + " and " + host + ")");
  };
  for (std::size_t h = 0; h < list.size(); ++h) {
    MapReader m(list[h], path + "." + std::to_string(h), root.source());
    Host host;
    host.name = m.text("name");
    if (host.name.empty() || host.name.find_first_of(" \t/:,") != std::string::npos) {
      m.fail("name",
             "expected a host name without spaces, '/', ':' or ',', got '" + host.name + "'");
    }
    host.address = m.text("address");
    in_addr a{};
    if (inet_pton(AF_INET, host.address.c_str(), &a) != 1) {
      m.fail("address", "expected an IPv4 address (e.g. 10.0.0.2), got '" + host.address + "'");
    }
    const std::uint32_t first_octet = ntohl(a.s_addr) >> 24;
    if (a.s_addr == 0 || (first_octet >= 224 && first_octet < 240)) {
      m.fail("address", "expected a unicast address of the host, got '" + host.address + "'");
    }
    for (const Host& other : sc.hosts) {
      if (other.name == host.name) m.fail("name", "two hosts are named '" + host.name + "'");
      if (other.address == host.address) {
        m.fail("address",
               "hosts " + other.name + " and " + host.name + " share address " + host.address);
      }
    }
    const YAML::Node runs = m.node("runs");
    if (!runs.IsSequence())
      fail_at(runs, m.path_of("runs"), *m.source(), "expected a list of processes");
    for (const YAML::Node& r : runs) {
      const std::string p = r.Scalar();
      std::vector<std::string> procs;
      auto robot_index = [&](const std::string& prefix) -> long {
        const std::string digits = p.substr(prefix.size());
        if (digits.empty() || digits.size() > 8 ||
            digits.find_first_not_of("0123456789") != std::string::npos)
          return -1;
        const long i = std::stol(digits);
        return i < n ? i : -1;
      };
      if (p == "launcher" || p == "monitor" || p == "leader") {
        procs.push_back(p);
      } else if (p == "plants" || p == "agents" || p == "robots") {
        for (long i = 0; i < n; ++i) {
          if (p != "agents") procs.push_back("plant" + std::to_string(i));
          if (p != "plants") procs.push_back("agent" + std::to_string(i));
        }
      } else if (p.rfind("plant", 0) == 0 && robot_index("plant") >= 0) {
        procs.push_back(p);
      } else if (p.rfind("agent", 0) == 0 && robot_index("agent") >= 0) {
        procs.push_back(p);
      } else if (p.rfind("robot", 0) == 0 && robot_index("robot") >= 0) {
        procs.push_back("plant" + p.substr(5));
        procs.push_back("agent" + p.substr(5));
      } else {
        fail_at(
            r, m.path_of("runs"), *m.source(),
            "expected launcher, monitor, leader, plants, agents, robots, or plant<i>, agent<i>, "
            "robot<i> with i < robots.count, got '" +
                p + "'");
      }
      for (const std::string& q : procs) {
        place(m, host.name, q);
        host.runs.push_back(q);
      }
    }
    m.finish();
    sc.hosts.push_back(host);
  }
  std::vector<std::string> missing;
  for (const std::string& p :
       {std::string("launcher"), std::string("monitor"), std::string("leader")}) {
    if (!placed.count(p)) missing.push_back(p);
  }
  for (long i = 0; i < n; ++i) {
    for (const char* kind : {"plant", "agent"}) {
      if (!placed.count(kind + std::to_string(i))) missing.push_back(kind + std::to_string(i));
    }
  }
  if (!missing.empty()) {
    std::string names;
    for (const std::string& p : missing) names += (names.empty() ? "" : ", ") + p;
    fail_at(list, path, *root.source(), "every process needs a host; not placed: " + names);
  }
  const int launcher = sc.host_of("launcher");
  for (std::size_t i = 0; i < sc.faults.size(); ++i) {
    const FaultEvent& f = sc.faults[i];
    if (!f.action.empty() && sc.host_of(f.process) != launcher) {
      fail_at(list, path, *root.source(),
              "faults." + std::to_string(i) + ": " + f.action + " " + f.process +
                  ": it runs on host " + sc.hosts[sc.host_of(f.process)].name +
                  ", and the launcher kills and restarts processes of its own host only (" +
                  sc.hosts[launcher].name + ")");
    }
  }
}

void read_faults(MapReader& root, Scenario& sc) {
  if (!root.has("faults")) {
    root.node("faults");
    return;
  }
  const YAML::Node list = root.node("faults");
  const std::string path = root.path_of("faults");
  if (!list.IsSequence()) fail_at(list, path, *root.source(), "expected a list of fault events");
  const long n = sc.robot_count;
  for (std::size_t i = 0; i < list.size(); ++i) {
    MapReader m(list[i], path + "." + std::to_string(i), root.source());
    FaultEvent ev;
    ev.at_s = m.number("at_s", Range::closed(0.0, sc.duration_s));
    const bool is_kill = m.has("kill");
    const bool is_restart = m.has("restart");
    if (is_kill || is_restart) {
      const std::string key = is_kill ? "kill" : "restart";
      ev.action = key;
      ev.process = m.text(key);
      const bool agent = ev.process.rfind("agent", 0) == 0;
      const bool plant = ev.process.rfind("plant", 0) == 0;
      const std::string digits = ev.process.size() > 5 ? ev.process.substr(5) : "";
      const bool numeric = !digits.empty() && digits.size() < 9 &&
                           std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; });
      if (!(agent || plant) || !numeric || std::stol(digits) >= n) {
        m.fail(key, "expected agent<i> or plant<i> with i < robots.count, got '" + ev.process + "'");
      }
      if (is_kill && is_restart) m.fail("restart", "one action per event");
      ev.restore_state = m.boolean("restore_state", false);
      if (ev.restore_state && (is_kill || !agent)) {
        m.fail("restore_state", "only a restarted agent can restore its controller state");
      }
      if (m.has("link")) m.fail("link", "a kill / restart event has no link change; make it a separate event");
    } else {
      FaultCommand f;
      if (!m.has("link")) m.fail("link", "a fault event needs link (or kill / restart)");
      const YAML::Node l = m.node("link");
      if (l.IsScalar() && l.Scalar() == "all") {
        f.kind = "all";
      } else {
        MapReader lm(l, m.path_of("link"), m.source());
        f.kind = lm.choice("kind", "neighbour", {"neighbour", "leader", "plant", "command", "all"});
        const Range robot = Range::closed(-1, static_cast<double>(n - 1));
        f.from = lm.integer("from", -1, robot);
        f.to = lm.integer("to", -1, robot);
        lm.finish();
      }
      f.clear = m.boolean("clear", false);
      if (m.has("delay_s")) f.delay_s = m.number("delay_s", Range::closed(0.0, 3600.0));
      if (m.has("jitter_s")) f.jitter_s = m.number("jitter_s", Range::closed(0.0, 3600.0));
      if (m.has("loss_p")) f.loss_p = m.number("loss_p", Range::closed(0.0, 1.0));
      if (m.has("down")) f.down = m.boolean("down", false);
      for (const char* k : {"delay_s", "jitter_s", "loss_p", "down"}) m.node(k);
      ev.link = f;
    }
    for (const char* k : {"kill", "restart", "link"}) m.node(k);
    m.finish();
    sc.faults.push_back(ev);
  }
}

void check_information_flow(const Scenario& sc) {
  if (sc.consensus.kp == 0.0) {
    if (sc.robot_count > 1 && !is_connected(sc.adjacency)) {
      throw ScenarioError(sc.file + ": graph: without a leader term (consensus.kp = 0) the "
                          "graph must be connected (directed: have a spanning tree)");
    }
    return;
  }
  if (!leader_reaches_all(sc.adjacency, sc.pinning())) {
    throw ScenarioError(sc.file + ": graph.pinned: some robots receive no information from the "
                        "leader, directly or through their in-neighbours");
  }
}

}  // namespace

LinkConfig LinkFaultConfig::to_link_config() const {
  LinkConfig c;
  if (jitter == "none") {
    c.delay.kind = delay_s > 0.0 ? DelayModel::Kind::kConstant : DelayModel::Kind::kNone;
  } else if (jitter == "uniform") {
    c.delay.kind = DelayModel::Kind::kUniform;
  } else if (jitter == "normal") {
    c.delay.kind = DelayModel::Kind::kNormal;
  } else {
    c.delay.kind = DelayModel::Kind::kExponential;
  }
  c.delay.delay_s = delay_s;
  c.delay.jitter_s = jitter_s;
  if (loss == "bernoulli") {
    c.loss.kind = LossModel::Kind::kBernoulli;
    c.loss.p = loss_p;
  } else if (loss == "gilbert_elliott") {
    c.loss.kind = LossModel::Kind::kGilbertElliott;
    c.loss.p_fail = ge_p_fail;
    c.loss.p_recover = ge_p_recover;
    c.loss.loss_good = ge_loss_good;
    c.loss.loss_bad = ge_loss_bad;
  }
  c.reorder = reorder;
  c.outages = outages;
  return c;
}

int Scenario::host_of(const std::string& process) const {
  for (std::size_t h = 0; h < hosts.size(); ++h) {
    if (std::find(hosts[h].runs.begin(), hosts[h].runs.end(), process) != hosts[h].runs.end())
      return static_cast<int>(h);
  }
  return -1;
}

bool Scenario::has_process_faults() const {
  return std::any_of(faults.begin(), faults.end(), [](const FaultEvent& e) { return !e.action.empty(); });
}

bool NetworkConfig::applies(const std::string& kind) const {
  return std::find(applies_to.begin(), applies_to.end(), kind) != applies_to.end();
}

long Scenario::steps() const { return std::lround(duration_s / dt_s); }

const PlantConfig& Scenario::plant_of(long robot) const {
  for (const RobotOverride& o : per_robot) {
    if (o.robot == robot && o.plant) return *o.plant;
  }
  return plant;
}

const TrackerConfig& Scenario::tracker_of(long robot) const {
  for (const RobotOverride& o : per_robot) {
    if (o.robot == robot && o.tracker) return *o.tracker;
  }
  return tracker;
}

Eigen::VectorXd Scenario::pinning() const {
  Eigen::VectorXd b = Eigen::VectorXd::Zero(robot_count);
  if (pinned_all) {
    b.setConstant(consensus.kp);
  } else {
    for (long i : pinned) b(i) = consensus.kp;
  }
  return b;
}

namespace {

/// robots.sensors: {noise: {...}, quantization: {...}}, each map of the four channels.
void read_sensors(MapReader& robots, Scenario& sc) {
  MapReader sensors = robots.map("sensors", true);
  auto channels = [&](const std::string& key) {
    MapReader m = sensors.map(key, true);
    SensorChannels c;
    c.position_m = m.number("position_m", 0.0, Range::closed(0.0, 1e3));
    c.angle_rad = m.number("angle_rad", 0.0, Range::closed(0.0, 10.0));
    c.velocity_mps = m.number("velocity_mps", 0.0, Range::closed(0.0, 1e3));
    c.angular_velocity_radps = m.number("angular_velocity_radps", 0.0, Range::closed(0.0, 1e3));
    m.finish();
    return c;
  };
  sc.sensors.noise_std = channels("noise");
  sc.sensors.quantization = channels("quantization");
  sensors.finish();
}

}  // namespace

Scenario parse_scenario(const std::string& yaml_text, const std::string& file,
                        const std::vector<std::string>& overrides) {
  auto source = std::make_shared<Source>();
  source->file = file;
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::ParserException& e) {
    throw ScenarioError(file + ":" + std::to_string(e.mark.line + 1) + ":" +
                        std::to_string(e.mark.column + 1) + ": YAML syntax error: " + e.msg);
  }
  for (const auto& o : overrides) apply_override(root, o, *source);

  Scenario sc;
  sc.file = file;
  MapReader top(root, "", source);
  // First: the kinds the rest of the file may name.
  sc.plugins = read_plugins(top, file);
  sc.name = top.text("name", std::filesystem::path(file).stem().string());
  sc.description = top.text("description", "");
  sc.seed = static_cast<std::uint64_t>(top.integer("seed", 1, Range::closed(0, 9007199254740992.0)));

  MapReader time = top.map("time");
  sc.dt_s = time.number("dt_s", 0.01, Range::left_open(0.0, 10.0));
  sc.duration_s = time.number("duration_s", Range::left_open(0.0, 1e7));
  sc.substeps = time.integer("substeps", 1, Range::closed(1, 10000));
  time.finish();
  const double ratio = sc.duration_s / sc.dt_s;
  if (std::abs(ratio - std::round(ratio)) > 1e-6 * std::max(1.0, ratio)) {
    time.fail("duration_s", "must be a whole number of steps of dt_s (" +
                                std::to_string(sc.duration_s) + " / " + std::to_string(sc.dt_s) + ")");
  }

  MapReader robots = top.map("robots");
  sc.robot_count = robots.integer("count", Range::closed(1, 1000));
  {
    MapReader p = robots.map("plant");
    sc.plant = read_plant(p);
  }
  sc.tracker = read_tracker(robots, "tracker", sc.plant);
  read_robot_overrides(robots, sc);
  read_sensors(robots, sc);
  read_initial(robots, sc);
  robots.finish();

  read_graph(top, sc);
  read_formation(top, sc);
  read_leader(top, sc);
  read_consensus(top, sc);
  read_network(top, sc);
  read_faults(top, sc);
  check_information_flow(sc);
  read_hosts(top, sc);

  MapReader rt = top.map("realtime", true);
  sc.stale_timeout_s = rt.number("stale_timeout_s", 5.0 * sc.dt_s, Range::left_open(0.0, 3600.0));
  sc.stale_neighbour = rt.choice("stale_neighbour", "hold", {"hold", "drop", "halt"});
  rt.finish();

  MapReader dds = top.map("dds", true);
  sc.dds_naming = dds.choice("naming", "formation", {"formation", "ros2"});
  dds.finish();

  MapReader sec = top.map("security", true);
  sc.security_enabled = sec.boolean("enabled", false);
  sc.security_dir = sec.text("dir", "");
  if (sc.security_enabled && sc.security_dir.empty()) {
    sec.fail("dir", "security.enabled needs the directory `formation certs DIR` made");
  }
  if (!sc.security_dir.empty() && std::filesystem::path(sc.security_dir).is_relative()) {
    sc.security_dir =
        (std::filesystem::absolute(std::filesystem::path(file).parent_path()) / sc.security_dir)
            .lexically_normal()
            .string();
  }
  sec.finish();

  MapReader out = top.map("output", true);
  sc.output_dir = out.text("dir", "runs");
  sc.output_every = out.integer("every", 1, Range::closed(1, 1e9));
  sc.controller_state_every = out.integer("controller_state_every", 0, Range::closed(0, 1e9));
  sc.plant_state_every = out.integer("plant_state_every", 0, Range::closed(0, 1e9));
  for (std::size_t i = 0; i < sc.faults.size(); ++i) {
    if (sc.faults[i].restore_state && sc.controller_state_every == 0) {
      out.fail("controller_state_every",
               "faults." + std::to_string(i) +
                   ".restore_state restores the state an agent logged: set "
                   "output.controller_state_every > 0");
    }
  }
  out.finish();
  top.finish();
  return sc;
}

Scenario load_scenario(const std::string& file, const std::vector<std::string>& overrides) {
  std::ifstream in(file);
  if (!in) throw ScenarioError(file + ": cannot open the scenario file");
  std::stringstream text;
  text << in.rdbuf();
  return parse_scenario(text.str(), file, overrides);
}

namespace {

void emit_link_fault(YAML::Emitter& e, const LinkFaultConfig& f) {
  e << YAML::Key << "delay_s" << YAML::Value << f.delay_s;
  e << YAML::Key << "jitter" << YAML::Value << f.jitter;
  e << YAML::Key << "jitter_s" << YAML::Value << f.jitter_s;
  e << YAML::Key << "loss" << YAML::Value << f.loss;
  e << YAML::Key << "loss_p" << YAML::Value << f.loss_p;
  e << YAML::Key << "ge_p_fail" << YAML::Value << f.ge_p_fail;
  e << YAML::Key << "ge_p_recover" << YAML::Value << f.ge_p_recover;
  e << YAML::Key << "ge_loss_good" << YAML::Value << f.ge_loss_good;
  e << YAML::Key << "ge_loss_bad" << YAML::Value << f.ge_loss_bad;
  e << YAML::Key << "reorder" << YAML::Value << f.reorder;
  e << YAML::Key << "outages" << YAML::Value << YAML::BeginSeq;
  for (const TimeWindow& w : f.outages) {
    e << YAML::Flow << YAML::BeginMap << YAML::Key << "start_s" << YAML::Value << w.start_s
      << YAML::Key << "end_s" << YAML::Value << w.end_s << YAML::EndMap;
  }
  e << YAML::EndSeq;
}

}  // namespace

namespace {

void emit_plant(YAML::Emitter& e, const PlantConfig& pc) {
  e << YAML::BeginMap;
  e << YAML::Key << "model" << YAML::Value << pc.model;
  if (!pc.input_max.empty())
    e << YAML::Key << "input_max" << YAML::Value << YAML::Flow << pc.input_max;
  emit_params(e, pc.params);
  e << YAML::EndMap;
}

/// A tracker without parameters is written by name.
void emit_tracker(YAML::Emitter& e, const TrackerConfig& t) {
  if (t.params.empty()) {
    e << t.type;
    return;
  }
  e << YAML::BeginMap << YAML::Key << "type" << YAML::Value << t.type;
  emit_params(e, t.params);
  e << YAML::EndMap;
}

}  // namespace

std::string to_yaml(const Scenario& sc) {
  YAML::Emitter e;
  e.SetDoublePrecision(17);
  e << YAML::BeginMap;
  e << YAML::Key << "name" << YAML::Value << sc.name;
  e << YAML::Key << "description" << YAML::Value << sc.description;
  e << YAML::Key << "plugins" << YAML::Value << YAML::Flow << sc.plugins;
  e << YAML::Key << "seed" << YAML::Value << sc.seed;

  e << YAML::Key << "time" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "dt_s" << YAML::Value << sc.dt_s;
  e << YAML::Key << "duration_s" << YAML::Value << sc.duration_s;
  e << YAML::Key << "substeps" << YAML::Value << sc.substeps;
  e << YAML::EndMap;

  e << YAML::Key << "robots" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "count" << YAML::Value << sc.robot_count;
  e << YAML::Key << "plant" << YAML::Value;
  emit_plant(e, sc.plant);
  e << YAML::Key << "tracker" << YAML::Value;
  emit_tracker(e, sc.tracker);
  if (!sc.per_robot.empty()) {
    e << YAML::Key << "per_robot" << YAML::Value << YAML::BeginSeq;
    for (const RobotOverride& o : sc.per_robot) {
      e << YAML::BeginMap << YAML::Key << "robot" << YAML::Value << o.robot;
      if (o.plant) {
        e << YAML::Key << "plant" << YAML::Value;
        emit_plant(e, *o.plant);
      }
      if (o.tracker) {
        e << YAML::Key << "tracker" << YAML::Value;
        emit_tracker(e, *o.tracker);
      }
      e << YAML::EndMap;
    }
    e << YAML::EndSeq;
  }
  auto emit_channels = [&](const char* key, const SensorChannels& c) {
    e << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key
      << "position_m" << YAML::Value << c.position_m << YAML::Key << "angle_rad" << YAML::Value
      << c.angle_rad << YAML::Key << "velocity_mps" << YAML::Value << c.velocity_mps << YAML::Key
      << "angular_velocity_radps" << YAML::Value << c.angular_velocity_radps << YAML::EndMap;
  };
  e << YAML::Key << "sensors" << YAML::Value << YAML::BeginMap;
  emit_channels("noise", sc.sensors.noise_std);
  emit_channels("quantization", sc.sensors.quantization);
  e << YAML::EndMap;
  e << YAML::Key << "initial" << YAML::Value << YAML::BeginSeq;
  for (const Pose2& p : sc.initial_poses) {
    e << YAML::Flow << YAML::BeginMap << YAML::Key << "x" << YAML::Value << p.x << YAML::Key
      << "y" << YAML::Value << p.y << YAML::Key << "theta" << YAML::Value << p.theta
      << YAML::EndMap;
  }
  e << YAML::EndSeq << YAML::EndMap;

  e << YAML::Key << "graph" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "topology" << YAML::Value << "explicit";
  e << YAML::Key << "directed" << YAML::Value << sc.directed;
  e << YAML::Key << "adjacency" << YAML::Value << YAML::BeginSeq;
  for (long i = 0; i < sc.robot_count; ++i) {
    e << YAML::Flow << YAML::BeginSeq;
    for (long j = 0; j < sc.robot_count; ++j) e << sc.adjacency(i, j);
    e << YAML::EndSeq;
  }
  e << YAML::EndSeq;
  e << YAML::Key << "pinned" << YAML::Value;
  if (sc.pinned_all) {
    e << "all";
  } else {
    e << YAML::Flow << YAML::BeginSeq;
    for (long i : sc.pinned) e << i;
    e << YAML::EndSeq;
  }
  e << YAML::EndMap;

  e << YAML::Key << "formation" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "shape" << YAML::Value << "explicit";
  e << YAML::Key << "rotate_with_leader" << YAML::Value << sc.rotate_with_leader;
  e << YAML::Key << "offsets" << YAML::Value << YAML::BeginSeq;
  for (const Vec2& o : sc.offsets) e << YAML::Flow << YAML::BeginSeq << o.x() << o.y() << YAML::EndSeq;
  e << YAML::EndSeq << YAML::EndMap;

  const LeaderConfig& l = sc.leader;
  e << YAML::Key << "leader" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "trajectory" << YAML::Value << l.trajectory;
  emit_params(e, l.params);
  e << YAML::Key << "initial_heading_rad" << YAML::Value << l.initial_heading_rad;
  e << YAML::EndMap;

  e << YAML::Key << "consensus" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "order" << YAML::Value << consensus_order_name(sc.consensus.order);
  e << YAML::Key << "law" << YAML::Value << sc.consensus_law;
  emit_params(e, sc.consensus_law_params);
  e << YAML::Key << "kp" << YAML::Value << sc.consensus.kp;
  if (sc.consensus.order == ConsensusOrder::kDouble) {
    e << YAML::Key << "kv" << YAML::Value << sc.consensus.kv;
    e << YAML::Key << "acceleration_feedforward" << YAML::Value
      << sc.consensus.acceleration_feedforward;
    e << YAML::Key << "reference_start" << YAML::Value
      << reference_start_name(sc.consensus.reference_start);
    e << YAML::Key << "reference" << YAML::Value << reference_mode_name(sc.consensus.reference);
  }
  e << YAML::EndMap;

  const NetworkConfig& net = sc.network;
  e << YAML::Key << "network" << YAML::Value << YAML::BeginMap;
  emit_link_fault(e, net.defaults);
  e << YAML::Key << "applies_to" << YAML::Value << YAML::Flow << net.applies_to;
  e << YAML::Key << "symmetric_delay" << YAML::Value << net.symmetric_delay;
  e << YAML::Key << "symmetric_links" << YAML::Value << net.symmetric_links;
  e << YAML::Key << "on_loss" << YAML::Value << net.on_loss;
  e << YAML::Key << "links" << YAML::Value << YAML::BeginSeq;
  for (const LinkOverride& o : net.links) {
    e << YAML::BeginMap << YAML::Key << "kind" << YAML::Value << o.kind;
    if (o.kind == "neighbour") e << YAML::Key << "from" << YAML::Value << o.from;
    e << YAML::Key << "to" << YAML::Value << o.to;
    emit_link_fault(e, o.fault);
    e << YAML::EndMap;
  }
  e << YAML::EndSeq;
  e << YAML::Key << "partitions" << YAML::Value << YAML::BeginSeq;
  for (const Partition& p : net.partitions) {
    e << YAML::Flow << YAML::BeginMap << YAML::Key << "robots" << YAML::Value << YAML::Flow << p.robots
      << YAML::Key << "start_s" << YAML::Value << p.start_s << YAML::Key << "end_s" << YAML::Value
      << p.end_s << YAML::EndMap;
  }
  e << YAML::EndSeq;
  e << YAML::EndMap;

  e << YAML::Key << "faults" << YAML::Value << YAML::BeginSeq;
  for (const FaultEvent& f : sc.faults) {
    e << YAML::Flow << YAML::BeginMap << YAML::Key << "at_s" << YAML::Value << f.at_s;
    if (!f.action.empty()) {
      e << YAML::Key << f.action << YAML::Value << f.process;
      if (f.action == "restart" && f.process.rfind("agent", 0) == 0)
        e << YAML::Key << "restore_state" << YAML::Value << f.restore_state;
    } else {
      const FaultCommand& c = *f.link;
      e << YAML::Key << "link" << YAML::Value << YAML::BeginMap << YAML::Key << "kind" << YAML::Value << c.kind
        << YAML::Key << "from" << YAML::Value << c.from << YAML::Key << "to" << YAML::Value << c.to << YAML::EndMap;
      e << YAML::Key << "clear" << YAML::Value << c.clear;
      if (c.delay_s) e << YAML::Key << "delay_s" << YAML::Value << *c.delay_s;
      if (c.jitter_s) e << YAML::Key << "jitter_s" << YAML::Value << *c.jitter_s;
      if (c.loss_p) e << YAML::Key << "loss_p" << YAML::Value << *c.loss_p;
      if (c.down) e << YAML::Key << "down" << YAML::Value << *c.down;
    }
    e << YAML::EndMap;
  }
  e << YAML::EndSeq;

  e << YAML::Key << "realtime" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "stale_timeout_s" << YAML::Value << sc.stale_timeout_s;
  e << YAML::Key << "stale_neighbour" << YAML::Value << sc.stale_neighbour;
  e << YAML::EndMap;

  if (!sc.hosts.empty()) {
    e << YAML::Key << "hosts" << YAML::Value << YAML::BeginSeq;
    for (const Host& h : sc.hosts) {
      e << YAML::Flow << YAML::BeginMap << YAML::Key << "name" << YAML::Value << h.name << YAML::Key
        << "address" << YAML::Value << h.address << YAML::Key << "runs" << YAML::Value << YAML::Flow
        << h.runs << YAML::EndMap;
    }
    e << YAML::EndSeq;
  }
  if (sc.dds_naming != "formation") {
    e << YAML::Key << "dds" << YAML::Value << YAML::BeginMap;
    e << YAML::Key << "naming" << YAML::Value << sc.dds_naming;
    e << YAML::EndMap;
  }
  if (sc.security_enabled || !sc.security_dir.empty()) {
    e << YAML::Key << "security" << YAML::Value << YAML::BeginMap;
    e << YAML::Key << "enabled" << YAML::Value << sc.security_enabled;
    e << YAML::Key << "dir" << YAML::Value << sc.security_dir;
    e << YAML::EndMap;
  }

  e << YAML::Key << "output" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "dir" << YAML::Value << sc.output_dir;
  e << YAML::Key << "every" << YAML::Value << sc.output_every;
  e << YAML::Key << "controller_state_every" << YAML::Value << sc.controller_state_every;
  e << YAML::Key << "plant_state_every" << YAML::Value << sc.plant_state_every;
  e << YAML::EndMap;
  e << YAML::EndMap;
  return std::string(e.c_str()) + "\n";
}

}  // namespace formation::scenario

#pragma once
/// A kind's parameters (core/params.hpp) read from and written to YAML: the two visitors
/// behind robots.plant, robots.tracker and leader.

#include <yaml-cpp/yaml.h>

#include "core/params.hpp"
#include "scenario/yaml_reader.hpp"

namespace formation::scenario {

/// Reads every field of `params` from the map (each absent key keeps its default); the
/// caller finishes the map.
void read_params(MapReader& map, Params& params);

/// Writes every field as `key: value` into the map being emitted.
void emit_params(YAML::Emitter& e, const Params& params);

/// A signal: a number (constant) or {kind: constant | sinusoid | random, ...}.
SignalSpec read_signal(MapReader& parent, const std::string& key);
void emit_signal(YAML::Emitter& e, const std::string& key, const SignalSpec& s);

}  // namespace formation::scenario

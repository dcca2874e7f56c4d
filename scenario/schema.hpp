#pragma once
/// The JSON Schema (draft 2020-12) of a scenario file: every key the reader accepts, with its
/// type, range, default and meaning, the kinds' parameters taken from their declarations
/// (core/params.hpp) for every kind in the catalogue (plugins loaded so far included). Editors
/// use it to complete and check scenario files (`formation schema > formation.schema.json`).
/// The reader stays the authority: the schema cannot express checks across keys (a tracker
/// that drives the plant, robots.count poses, a connected graph), so a file it accepts may
/// still be refused, with file:line:column.

#include <string>

namespace formation::scenario {

/// The schema as indented JSON text.
std::string scenario_schema();

}  // namespace formation::scenario

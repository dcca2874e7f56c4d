#pragma once
/// Loading plugins (core/plugin.hpp) into the catalogue.

#include <string>
#include <vector>

namespace formation::scenario {

/// Loads the shared library at `path` (absolute) once per process and adds its kinds to the
/// catalogue; loading the same file again does nothing. Throws std::runtime_error with the
/// reason: the file cannot be loaded, it is not a formation plugin, it was built against
/// another plugin API version, its registration threw, or one of its kinds clashes with one
/// already in the catalogue. A failed plugin adds nothing. Thread-safe, but a plugin that adds
/// kinds must be loaded before other threads look kinds up (`formation sweep` reads its base
/// scenario, and so loads its plugins, before it starts its workers).
void load_plugin(const std::string& path);

/// The plugins loaded so far, in load order.
const std::vector<std::string>& loaded_plugins();

}  // namespace formation::scenario

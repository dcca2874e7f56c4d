#pragma once
/// The plugin API: a shared library that adds plants, trackers, trajectories, consensus laws
/// and formation shapes to the catalogue. A scenario names it (`plugins: [path/to/libmine.so]`),
/// and `formation sim`, every process of `formation run`, sweeps and `formation compare` load it
/// before they read anything else, so its kinds are used exactly like the built-in ones.
///
/// A plugin is one or more C++ files compiled against this header and linked to
/// formation::core (CMake: `find_package(formation)`, examples/plugin/):
///
///     #include "core/plugin.hpp"  // installed in <prefix>/include/formation
///     FORMATION_PLUGIN(catalog) {
///       catalog.trackers.push_back(formation::typed_tracker_kind<MyParams>(...));
///     }
///
/// The kinds' types (core/catalog.hpp, core/params.hpp, the Plant, Tracker and ConsensusLaw
/// interfaces) are the API: FORMATION_PLUGIN_API_VERSION changes whenever one of them changes
/// in a way that breaks a compiled plugin, and a plugin built against another version is
/// refused when it is loaded.

#include "core/catalog.hpp"

#define FORMATION_PLUGIN_API_VERSION 3

namespace formation {

inline constexpr int kPluginApiVersion = FORMATION_PLUGIN_API_VERSION;

/// The two symbols every plugin exports (FORMATION_PLUGIN defines them).
inline constexpr const char* kPluginVersionSymbol = "formation_plugin_api_version";
inline constexpr const char* kPluginRegisterSymbol = "formation_plugin_register";
using PluginVersionFn = int (*)();
using PluginRegisterFn = void (*)(Catalog*);

}  // namespace formation

/// Defines the plugin's entry points; the block that follows adds kinds to `catalog`
/// (a formation::Catalog&). It may throw: the scenario that loads the plugin then fails with
/// the message.
#define FORMATION_PLUGIN(catalog)                                                        \
  static void formation_plugin_add_kinds(::formation::Catalog& catalog);                 \
  extern "C" __attribute__((visibility("default"))) int formation_plugin_api_version() { \
    return FORMATION_PLUGIN_API_VERSION;                                                 \
  }                                                                                      \
  extern "C" __attribute__((visibility("default"))) void formation_plugin_register(      \
      ::formation::Catalog* c) {                                                         \
    formation_plugin_add_kinds(*c);                                                      \
  }                                                                                      \
  static void formation_plugin_add_kinds(::formation::Catalog& catalog)

#include "scenario/plugins.hpp"

#include <dlfcn.h>

#include <algorithm>
#include <mutex>
#include <stdexcept>

#include "core/plugin.hpp"

namespace formation::scenario {
namespace {

std::vector<std::string>& loaded() {
  static std::vector<std::string> paths;
  return paths;
}

std::string dl_error() {
  const char* e = dlerror();
  return e != nullptr ? e : "unknown error";
}

}  // namespace

const std::vector<std::string>& loaded_plugins() { return loaded(); }

void load_plugin(const std::string& path) {
  static std::mutex mutex;  // sweep workers read scenarios in parallel
  std::lock_guard<std::mutex> lock(mutex);
  if (std::find(loaded().begin(), loaded().end(), path) != loaded().end()) return;
  // Never closed: the kinds' factories and vtables live in the library.
  void* library = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (library == nullptr)
    throw std::runtime_error("cannot load plugin " + path + ": " + dl_error());
  auto version = reinterpret_cast<PluginVersionFn>(dlsym(library, kPluginVersionSymbol));
  auto add = reinterpret_cast<PluginRegisterFn>(dlsym(library, kPluginRegisterSymbol));
  if (version == nullptr || add == nullptr) {
    dlclose(library);
    throw std::runtime_error(path + " is not a formation plugin (it does not export " +
                             kPluginVersionSymbol + " and " + kPluginRegisterSymbol +
                             "; see core/plugin.hpp)");
  }
  const int v = version();
  if (v != kPluginApiVersion) {
    dlclose(library);
    throw std::runtime_error("plugin " + path + " was built against plugin API version " +
                             std::to_string(v) + ", this formation has version " +
                             std::to_string(kPluginApiVersion) +
                             ": rebuild it against this installation");
  }
  Catalog kinds;
  try {
    add(&kinds);
    extend_catalog(std::move(kinds), "plugin " + path);
  } catch (const std::exception& e) {
    // The library stays loaded: objects it made may still be alive in `kinds`' destructors.
    throw std::runtime_error(std::string(e.what()).starts_with("plugin ")
                                 ? e.what()
                                 : "plugin " + path + ": " + e.what());
  }
  loaded().push_back(path);
}

}  // namespace formation::scenario

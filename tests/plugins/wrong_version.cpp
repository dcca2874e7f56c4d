// A plugin built against another plugin API version: loading it must fail with a message.
#include "core/catalog.hpp"

extern "C" __attribute__((visibility("default"))) int formation_plugin_api_version() { return 999; }
extern "C" __attribute__((visibility("default"))) void formation_plugin_register(
    formation::Catalog*) {}

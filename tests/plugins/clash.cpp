// A plugin whose tracker takes a built-in name, and whose law is new: loading it must fail
// and add neither.
#include <memory>

#include "core/plugin.hpp"

FORMATION_PLUGIN(catalog) {
  catalog.laws.push_back(formation::typed_consensus_law_kind<formation::NoParams>(
      "clash_law", "never added", [](const formation::NoParams&) {
        return std::make_unique<formation::LinearConsensusLaw>();
      }));
  catalog.trackers.push_back(formation::typed_tracker_kind<formation::NoParams>(
      "direct", "takes a built-in name", {"single_integrator"},
      [](const formation::NoParams&, const formation::TrackerContext&) {
        return std::make_unique<formation::DirectTracker>();
      }));
}

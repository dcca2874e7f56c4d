#pragma once
/// plant_state.csv (output.plant_state_every = k > 0): every robot's true plant state at t_j and
/// the input its plant held over [t_j, t_j + dt] (after the command link and the actuator
/// limits), for the steps j < steps with j % k = 0, in controller_state.csv's long layout: step,
/// t_s, robot, variable, value, with the variables the plant's state_names() and then
/// "applied." + input_names() (e.g. th2_rad, applied.tau_2_Nm of the mobile manipulator). Rows
/// are ordered by step, then robot. `formation sim` writes it directly; in `formation run` each
/// plant process appends to logs/plant<i>.plant_state.csv and the launcher merges them. A
/// realtime plant switches its input when a command arrives: its row holds the input at t_j.

#include <filesystem>
#include <string>
#include <vector>

#include "core/model/plant.hpp"

namespace formation::io {

/// The per-plant file of a run directory.
std::filesystem::path plant_state_file(const std::filesystem::path& run_dir, int robot);

/// The variables of one plant's rows: state names, then "applied." + input names.
std::vector<std::string> plant_state_names(const Plant& plant);

/// Its values, in that order (x of state_dim, u of input_dim).
std::vector<double> plant_state_values(const PlantState& x, const PlantInput& u);

/// Merges the plants' files into run_dir/plant_state.csv; returns the rows written.
long merge_plant_state(const std::filesystem::path& run_dir, int robots);

}  // namespace formation::io

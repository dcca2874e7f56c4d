#include "io/plant_state.hpp"

#include "io/controller_state.hpp"

namespace formation::io {

namespace fs = std::filesystem;

fs::path plant_state_file(const fs::path& run_dir, int robot) {
  return run_dir / "logs" / ("plant" + std::to_string(robot) + ".plant_state.csv");
}

std::vector<std::string> plant_state_names(const Plant& plant) {
  std::vector<std::string> names = plant.state_names();
  for (const std::string& n : plant.input_names()) names.push_back("applied." + n);
  return names;
}

std::vector<double> plant_state_values(const PlantState& x, const PlantInput& u) {
  std::vector<double> v(x.data(), x.data() + x.size());
  v.insert(v.end(), u.data(), u.data() + u.size());
  return v;
}

long merge_plant_state(const fs::path& run_dir, int robots) {
  return merge_robot_rows(run_dir, robots, "plant_state.csv",
                          [&](int i) { return plant_state_file(run_dir, i); });
}

}  // namespace formation::io

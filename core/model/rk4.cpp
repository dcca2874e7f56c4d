#include "core/model/plant.hpp"

namespace formation {

PlantState rk4_step(const Plant& plant, double t_s, const PlantState& x, const PlantInput& u,
                    double dt_s, int substeps) {
  // A bad count would divide by zero; clamping keeps the periodic loop free of throws.
  const int n = substeps < 1 ? 1 : substeps;
  const double h = dt_s / n;
  // PlantState has a fixed capacity, so these locals and the temporaries of the sums below
  // live on the stack.
  PlantState xs = x;
  for (int i = 0; i < n; ++i) {
    // t from the step start (not accumulated) so sub-step times carry no rounding drift.
    const double t = t_s + i * h;
    const PlantState k1 = plant.derivative(t, xs, u);
    const PlantState k2 = plant.derivative(t + 0.5 * h, xs + (0.5 * h) * k1, u);
    const PlantState k3 = plant.derivative(t + 0.5 * h, xs + (0.5 * h) * k2, u);
    const PlantState k4 = plant.derivative(t + h, xs + h * k3, u);
    xs += (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  return xs;
}

}  // namespace formation

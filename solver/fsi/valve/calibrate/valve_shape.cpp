// fsi-valve-shape: the valve's ODE coefficients as functions of c, for the calibration
// proxy (calibrate/calibrate_valve.py) and for choosing the initial curvature term.
//   fsi-valve-shape VALVE.vtp [N] > shape.csv
// Columns: c, area [m^2], curvature_change = int (H - H_hat) dA [m], opening_flux =
// int g.n dA [m^3], min_change, max_change of H - H_hat over interior vertices [1/m].
// Not a pipeline stage: a helper of the calibration procedure (README.md there).
#include <cstdio>
#include <exception>
#include <string>

#include "pipeline/errors.hpp"
#include "solver/fsi/valve/valve_dynamics.hpp"
#include "pipeline/valve/valve_geometry.hpp"

int main(int argc, char** argv) {
  if (argc < 2 || std::string(argv[1]) == "--help") {
    std::fprintf(stderr, "usage: fsi-valve-shape VALVE.vtp [N intervals, default 20] > shape.csv\n");
    return argc < 2 ? 1 : 0;
  }
  try {
    const std::string file = argv[1];
    const int n = argc > 2 ? std::stoi(argv[2]) : 20;
    const auto surface = pulmo::valve_geometry::read_valve_surface(file, true);
    const auto rows = pulmo::fsi::valve::tabulate_valve_shape(surface, n);
    std::printf("c,area,curvature_change,opening_flux,min_change,max_change\n");
    for (const auto& r : rows)
      std::printf("%.6g,%.9g,%.9g,%.9g,%.9g,%.9g\n", r.c, r.area, r.curvature_change, r.opening_flux, r.min_change,
                  r.max_change);
    return 0;
  } catch (const pulmo::InputError& e) {
    std::fprintf(stderr, "fsi-valve-shape: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fsi-valve-shape: %s\n", e.what());
    return 2;
  }
}

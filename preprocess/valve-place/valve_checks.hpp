// Measurements of a placed valve that the stages log and the tests assert: how far it
// stays inside the lumen, the open orifice against the lumen area, and the widest gap the
// closed leaflets leave for flow along the axis.
#pragma once
#include "preprocess/valve-place/registration.hpp"
#include "preprocess/valve-place/surface_tools.hpp"

class vtkPolyData;

namespace pulmo::valve {

double max_signed_distance(const Points& x, const Lumen& lumen);  // m; <= 0: all inside

struct Orifice {
  double level = 0;       // m along the axis from `centre`
  double lumen_area = 0;  // m^2, lumen cross-section at that level
  double open_area = 0;   // m^2, the part of it whose axial line misses the valve
  double fraction() const { return lumen_area > 0 ? open_area / lumen_area : 0; }
};
// Lumen cross-section at the level of the valve's free edge (mean axial position of the
// FreeEdge points), sampled on a grid of `spacing`; a sample is open when the line through
// it along the axis meets no leaflet.
Orifice orifice_area(vtkPolyData* valve, const Lumen& lumen, const Vec3& centre, const Vec3& axis,
                     double spacing);

// Widest gap (m) left by a closed valve: over the lines along the axis through the lumen
// cross-section at the free-edge level, twice the largest distance from a line that misses
// every leaflet to the valve surface (0 when every line meets a leaflet).
double widest_gap(vtkPolyData* valve, const Lumen& lumen, const Vec3& centre, const Vec3& axis, double spacing);

}  // namespace pulmo::valve

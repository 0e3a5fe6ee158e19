// A three-leaflet flat valve across the test pipe (axis z): each leaflet a 120-degree
// sector of a disc of radius `radius` at height `z`, with its own vertices (the sectors'
// radial edges are free edges, the arc is the attachment); normals +z (downstream); the
// opening field g swings a point at radius r downstream by 0.8 (R - r) and out towards
// 0.85 R, roughly a leaflet folding against the wall.
#pragma once
#include <memory>
#include <vector>

#include "pipeline/valve/valve_geometry.hpp"
#include "solver/fsi/riis/immersed_surface.hpp"

namespace pulmo::fsi::testing {

// The flat disc valve of the valve-on-a-pipe tests (time stepping, optimisations, implicit
// coupling): radius 12 mm across the 10 mm pipe at z = 16 mm, normal +z, opening field
// (0, 0, g_z).
std::vector<std::unique_ptr<riis::ImmersedSurface>> flat_disc_valve(double g_z = 0.006);

valve_geometry::ValveSurface three_sector_disc_valve(double radius, double z, int rings = 20, int segments = 25);

}  // namespace pulmo::fsi::testing

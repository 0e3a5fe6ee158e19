// A three-leaflet flat valve across the test pipe (axis z): each leaflet a 120-degree
// sector of a disc of radius `radius` at height `z`, with its own vertices (the sectors'
// radial edges are free edges, the arc is the attachment); normals +z (downstream); the
// opening field g swings a point at radius r downstream by 0.8 (R - r) and out towards
// 0.85 R, roughly a leaflet folding against the wall.
#pragma once
#include "pipeline/valve/valve_geometry.hpp"

namespace pulmo::fsi::testing {

valve_geometry::ValveSurface three_sector_disc_valve(double radius, double z, int rings = 20, int segments = 25);

}  // namespace pulmo::fsi::testing

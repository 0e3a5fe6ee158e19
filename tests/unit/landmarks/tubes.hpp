// Capped, tagged tube surfaces for the pulmo-landmarks tests, built like pulmo-surface's output
// (metres, CellEntityIds wall 1, inlet 2, outlet 3, BoundaryNames, one closed outward-oriented
// manifold): a centreline of straight pieces and circular arcs in the x-z plane, starting at the
// origin along +z, and a wall radius r(s, theta) about it.
#pragma once
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <vtkSmartPointer.h>

class vtkPolyData;

namespace pulmo::landmarks::test {

using Vec3 = Eigen::Vector3d;

struct Piece {
  double length;     // [m]: arc length of the piece
  double turn = 0;   // [rad]: turn about +y over the piece (0: straight); positive turns +z towards +x
};

struct TubeSpec {
  std::vector<Piece> pieces;
  // Wall radius [m] at arc length s and azimuth theta (from +x towards +y on the first
  // piece, right-handed about the tangent).
  std::function<double(double s, double theta)> radius;
  int around = 64;      // points per ring
  double spacing = 1e-3;  // ring spacing [m]
  int inlet_tag = 2, outlet_tag = 3;
};

struct Tube {
  vtkSmartPointer<vtkPolyData> surface;
  std::function<Vec3(double)> centre;   // centreline point at arc length s
  std::function<Vec3(double)> tangent;  // unit tangent at s
  double length = 0;
};

Tube make_tube(const TubeSpec& spec);
// A second closed tube (all wall, tag 1) appended to `a`: another vessel beside the first.
vtkSmartPointer<vtkPolyData> append_closed(vtkPolyData* a, vtkPolyData* b);

std::string write_temp(vtkPolyData* surface, const std::string& name);  // in ::testing::TempDir()

}  // namespace pulmo::landmarks::test

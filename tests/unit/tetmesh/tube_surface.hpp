// Test surfaces made on the fly: a capped, tagged cylinder as pulmo-surface writes it
// (metres, CellEntityIds wall 1, inlet 2 at z = 0, outlet 3 at z = length, BoundaryNames),
// and variants that must be refused (open, untagged, self-intersecting).
#pragma once
#include <cmath>
#include <string>

#include <vtkAppendPolyData.h>
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkIntArray.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkSmartPointer.h>

#include "pipeline/tags.hpp"
#include "pipeline/units.hpp"

namespace pulmo::test_surfaces {

struct TubeSpec {
  double radius = 0.01, length = 0.05;  // [m]
  int around = 24, along = 19, cap_rings = 4;
  double x_offset = 0;  // [m] shifts the tube along x
  double tilt = 0;      // [rad] tilts the axis in the x-z plane
};

// A closed cylinder; caps meshed by concentric rings (no fan singularity), triangles
// oriented outward.
inline vtkSmartPointer<vtkPolyData> make_tube(const TubeSpec& s = {}) {
  const double pi = std::acos(-1.0);
  auto pts = vtkSmartPointer<vtkPoints>::New();
  pts->SetDataTypeToDouble();
  auto polys = vtkSmartPointer<vtkCellArray>::New();
  auto tags = vtkSmartPointer<vtkIntArray>::New();
  tags->SetName(cell_entity_ids);
  auto add = [&](double r, double theta, double z) {
    const double x = r * std::cos(theta), y = r * std::sin(theta);
    // tilt: rotate (x, z) about the y axis, then shift
    const double xr = x * std::cos(s.tilt) + z * std::sin(s.tilt) + s.x_offset;
    const double zr = -x * std::sin(s.tilt) + z * std::cos(s.tilt);
    return pts->InsertNextPoint(xr, y, zr);
  };
  auto tri = [&](vtkIdType a, vtkIdType b, vtkIdType c, int tag) {
    const vtkIdType ids[3] = {a, b, c};
    polys->InsertNextCell(3, ids);
    tags->InsertNextValue(tag);
  };
  // Wall: rings at z_j, staggered by half a step for better triangles.
  std::vector<std::vector<vtkIdType>> ring(s.along + 1);
  for (int j = 0; j <= s.along; ++j)
    for (int i = 0; i < s.around; ++i)
      ring[j].push_back(add(s.radius, 2 * pi * (i + 0.5 * (j % 2)) / s.around, s.length * j / s.along));
  for (int j = 0; j < s.along; ++j)
    for (int i = 0; i < s.around; ++i) {
      const int n = (i + 1) % s.around;
      const vtkIdType a = ring[j][i], b = ring[j][n], c = ring[j + 1][i], d = ring[j + 1][n];
      if (j % 2 == 0) {
        tri(a, b, c, tag_wall), tri(b, d, c, tag_wall);
      } else {
        tri(a, b, d, tag_wall), tri(a, d, c, tag_wall);
      }
    }
  // Caps: rings of radius r_k with the same count of points, then a centre point.
  auto cap = [&](const std::vector<vtkIdType>& rim, double z, int j, int tag, bool outward_minus_z) {
    std::vector<vtkIdType> outer = rim;
    for (int k = s.cap_rings - 1; k >= 0; --k) {
      std::vector<vtkIdType> inner;
      if (k == 0) {
        inner.assign(1, add(0, 0, z));
      } else {
        const double r = s.radius * k / s.cap_rings;
        for (int i = 0; i < s.around; ++i)
          inner.push_back(add(r, 2 * pi * (i + 0.5 * ((j + s.cap_rings - k) % 2)) / s.around, z));
      }
      for (int i = 0; i < s.around; ++i) {
        const int n = (i + 1) % s.around;
        auto t = [&](vtkIdType a, vtkIdType b, vtkIdType c) {
          outward_minus_z ? tri(a, c, b, tag) : tri(a, b, c, tag);
        };
        if (inner.size() == 1) {
          t(outer[i], outer[n], inner[0]);
        } else {
          t(outer[i], outer[n], inner[i]);
          t(outer[n], inner[n], inner[i]);
        }
      }
      outer = inner;
    }
  };
  cap(ring[0], 0.0, 0, tag_inlet, true);
  cap(ring[s.along], s.length, s.along, tag_first_outlet, false);
  auto out = vtkSmartPointer<vtkPolyData>::New();
  out->SetPoints(pts);
  out->SetPolys(polys);
  out->GetCellData()->AddArray(tags);
  set_boundary_names(out, {{tag_wall, "wall"}, {tag_inlet, "inlet"}, {tag_first_outlet, "outlet"}});
  set_length_unit(out, "m");
  return out;
}

// Two tubes crossing each other: closed and manifold, but self-intersecting.
inline vtkSmartPointer<vtkPolyData> make_crossing_tubes() {
  TubeSpec a, b;
  b.tilt = 0.6, b.x_offset = 0.004;
  auto append = vtkSmartPointer<vtkAppendPolyData>::New();
  append->AddInputData(make_tube(a));
  append->AddInputData(make_tube(b));
  append->Update();
  auto out = vtkSmartPointer<vtkPolyData>::New();
  out->DeepCopy(append->GetOutput());
  set_boundary_names(out, {{tag_wall, "wall"}, {tag_inlet, "inlet"}, {tag_first_outlet, "outlet"}});
  set_length_unit(out, "m");
  return out;
}

}  // namespace pulmo::test_surfaces

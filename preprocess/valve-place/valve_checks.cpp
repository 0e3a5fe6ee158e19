#include "preprocess/valve-place/valve_checks.hpp"

#include <algorithm>
#include <cmath>
#include <functional>

#include <vtkCellLocator.h>
#include <vtkDataArray.h>
#include <vtkImplicitPolyDataDistance.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>

#include "pipeline/schemas.hpp"

namespace pulmo::valve {

double max_signed_distance(const Points& x, const Lumen& lumen) {
  double worst = -1e30;
  for (const auto& p : x) worst = std::max(worst, lumen.signed_distance(p));
  return worst;
}

namespace {

// The lumen section at the mean height of the valve's free edge, with a basis of its plane.
struct Section {
  Points loop;
  Vec3 origin, e1, e2;
  double level = 0, area = 0;
};

Section free_edge_section(vtkPolyData* valve, const Lumen& lumen, const Vec3& centre, const Vec3& axis) {
  vtkDataArray* fe = valve->GetPointData()->GetArray(schema::free_edge);
  double sum = 0;
  int n = 0;
  for (vtkIdType i = 0; i < valve->GetNumberOfPoints(); ++i)
    if (!fe || fe->GetComponent(i, 0) > 0.5) {
      Vec3 p;
      valve->GetPoint(i, p.data());
      sum += (p - centre).dot(axis);
      ++n;
    }
  Section s;
  s.level = n ? sum / n : 0.0;
  s.origin = centre + s.level * axis;
  s.loop = cross_section_loop(lumen.wall(), {s.origin, axis}, "valve check");
  s.area = loop_area(s.loop, axis);
  plane_basis(axis, s.e1, s.e2);
  return s;
}

bool inside_loop(const Section& s, const Vec3& p) {
  // Even-odd rule in the plane basis.
  const double px = (p - s.origin).dot(s.e1), py = (p - s.origin).dot(s.e2);
  bool in = false;
  for (size_t i = 0, j = s.loop.size() - 1; i < s.loop.size(); j = i++) {
    const double xi = (s.loop[i] - s.origin).dot(s.e1), yi = (s.loop[i] - s.origin).dot(s.e2);
    const double xj = (s.loop[j] - s.origin).dot(s.e1), yj = (s.loop[j] - s.origin).dot(s.e2);
    if ((yi > py) != (yj > py) && px < (xj - xi) * (py - yi) / (yj - yi) + xi) in = !in;
  }
  return in;
}

// Calls `visit(p)` for the grid samples p (spacing `spacing`) inside the section's loop.
void for_each_line(const Section& s, double spacing, const std::function<void(const Vec3&)>& visit) {
  double rmax = 0;
  for (const auto& p : s.loop) rmax = std::max(rmax, (p - s.origin).norm());
  const int n = int(std::ceil(rmax / spacing));
  for (int i = -n; i <= n; ++i)
    for (int j = -n; j <= n; ++j) {
      const Vec3 p = s.origin + (i * spacing) * s.e1 + (j * spacing) * s.e2;
      if (inside_loop(s, p)) visit(p);
    }
}

double axial_extent(vtkPolyData* valve) {
  double b[6];
  valve->GetBounds(b);
  return std::sqrt((b[1] - b[0]) * (b[1] - b[0]) + (b[3] - b[2]) * (b[3] - b[2]) + (b[5] - b[4]) * (b[5] - b[4]));
}

}  // namespace

Orifice orifice_area(vtkPolyData* valve, const Lumen& lumen, const Vec3& centre, const Vec3& axis, double spacing) {
  const Section s = free_edge_section(valve, lumen, centre, axis);
  vtkNew<vtkCellLocator> locator;
  locator->SetDataSet(valve);
  locator->BuildLocator();
  const double L = axial_extent(valve);
  long open = 0;
  locator->SetTolerance(0);
  for_each_line(s, spacing, [&](const Vec3& p) {
    Vec3 a = p - L * axis, b = p + L * axis;
    double t, x[3], pc[3];
    int sub;
    if (!locator->IntersectWithLine(a.data(), b.data(), 0.0, t, x, pc, sub)) ++open;
  });
  Orifice o;
  o.level = s.level;
  o.lumen_area = s.area;
  o.open_area = open * spacing * spacing;
  return o;
}

double widest_gap(vtkPolyData* valve, const Lumen& lumen, const Vec3& centre, const Vec3& axis, double spacing) {
  const Section s = free_edge_section(valve, lumen, centre, axis);
  vtkNew<vtkCellLocator> locator;
  locator->SetDataSet(valve);
  locator->BuildLocator();
  vtkNew<vtkImplicitPolyDataDistance> distance;
  distance->SetInput(valve);
  // The axial extent of the valve about the section: a flow path must cross all of it.
  double lo = 1e30, hi = -1e30;
  for (vtkIdType i = 0; i < valve->GetNumberOfPoints(); ++i) {
    Vec3 p;
    valve->GetPoint(i, p.data());
    const double h = (p - s.origin).dot(axis);
    lo = std::min(lo, h);
    hi = std::max(hi, h);
  }
  const double step = std::min(spacing, 2e-4);
  double widest = 0;
  for_each_line(s, spacing, [&](const Vec3& p) {
    Vec3 a = p + (lo - step) * axis, b = p + (hi + step) * axis;
    double t, x[3], pc[3];
    int sub;
    if (locator->IntersectWithLine(a.data(), b.data(), 0.0, t, x, pc, sub)) return;
    double nearest = 1e30;
    for (double z = lo; z <= hi; z += step) {
      const Vec3 q = p + z * axis;
      // A line that leaves the lumen is closed by the wall, not open to flow.
      if (lumen.signed_distance(q) > 0) return;
      nearest = std::min(nearest, std::abs(distance->EvaluateFunction(const_cast<double*>(q.data()))));
    }
    widest = std::max(widest, 2 * nearest);
  });
  return widest;
}

}  // namespace pulmo::valve

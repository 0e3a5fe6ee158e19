// Synthetic surfaces for the pulmo-surface tests: open tubes with known volume and caps.
#pragma once
#include <cmath>
#include <random>
#include <string>

#include <vtkPolyData.h>
#include <vtkSmartPointer.h>

#include "preprocess/surface/trimesh.hpp"

namespace pulmo::surface::test {

// Open straight tube along z, radius r, length l, n points around, m rings (m >= 2);
// triangles face outward. Volume of the capped tube: (n / 2) r^2 sin(2 pi / n) l.
inline TriMesh make_tube(double r, double l, int n, int m, double noise = 0, unsigned seed = 1) {
  TriMesh t;
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  for (int j = 0; j < m; ++j)
    for (int i = 0; i < n; ++i) {
      const double a = 2 * M_PI * i / n;
      const bool rim = j == 0 || j == m - 1;
      const double rr = r * (1 + (rim ? 0.0 : noise * g(rng)));
      t.points.emplace_back(rr * std::cos(a), rr * std::sin(a), l * j / (m - 1));
    }
  for (int j = 0; j + 1 < m; ++j)
    for (int i = 0; i < n; ++i) {
      const int a = j * n + i, b = j * n + (i + 1) % n, c = a + n, d = b + n;
      t.tris.push_back({a, b, d});
      t.tris.push_back({a, d, c});
    }
  t.tags.assign(t.tris.size(), 0);
  return t;
}

inline double prism_volume(double r, double l, int n) { return 0.5 * n * r * r * std::sin(2 * M_PI / n) * l; }
inline double polygon_area(double r, int n) { return 0.5 * n * r * r * std::sin(2 * M_PI / n); }

// Writes a TriMesh as a surface file (by extension) with an optional LengthUnit.
void write_mesh(const TriMesh& m, const std::string& path, const std::string& unit = "");
vtkSmartPointer<vtkPolyData> with_unit(const TriMesh& m, const std::string& unit);

}  // namespace pulmo::surface::test

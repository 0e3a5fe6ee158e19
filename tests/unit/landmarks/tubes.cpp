#include "tubes.hpp"

#include <cmath>

#include <gtest/gtest.h>
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkIdList.h>
#include <vtkIntArray.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>

#include "pipeline/tags.hpp"
#include "pipeline/units.hpp"
#include "pipeline/vtk_io.hpp"

namespace pulmo::landmarks::test {

namespace {
// The centreline: pieces in the x-z plane, frames e1 = y x t (in the plane), e2 = y.
struct Path {
  std::vector<Piece> pieces;
  void at(double s, Vec3* p, Vec3* t) const {
    Vec3 x = Vec3::Zero();
    double heading = 0;  // angle of the tangent from +z towards +x
    for (size_t i = 0; i < pieces.size() && s > 0; ++i) {
      const Piece& pc = pieces[i];
      const double l = i + 1 == pieces.size() ? s : std::min(s, pc.length);
      if (pc.turn == 0) {
        x += l * Vec3(std::sin(heading), 0, std::cos(heading));
      } else {
        const double k = pc.turn / pc.length, h1 = heading + k * l;
        x += Vec3((std::cos(heading) - std::cos(h1)) / k, 0, (std::sin(h1) - std::sin(heading)) / k);
        heading = h1;
      }
      s -= l;
    }
    *p = x;
    *t = Vec3(std::sin(heading), 0, std::cos(heading));
  }
};
}  // namespace

Tube make_tube(const TubeSpec& spec) {
  Path path{spec.pieces};
  double length = 0;
  for (const auto& p : spec.pieces) length += p.length;
  const int rings = std::max(2, int(std::ceil(length / spec.spacing)) + 1);
  const int n = spec.around;
  auto pts = vtkSmartPointer<vtkPoints>::New();
  auto tris = vtkSmartPointer<vtkCellArray>::New();
  std::vector<int> tags;
  for (int k = 0; k < rings; ++k) {
    const double s = length * k / (rings - 1);
    Vec3 c, t;
    path.at(s, &c, &t);
    const Vec3 e2 = Vec3::UnitY(), e1 = e2.cross(t);
    for (int j = 0; j < n; ++j) {
      const double th = 2 * M_PI * j / n;
      const Vec3 x = c + spec.radius(s, th) * (std::cos(th) * e1 + std::sin(th) * e2);
      pts->InsertNextPoint(x.data());
    }
  }
  auto id = [&](int k, int j) { return vtkIdType(k * n + (j % n)); };
  for (int k = 0; k + 1 < rings; ++k)
    for (int j = 0; j < n; ++j) {
      const vtkIdType a[3] = {id(k, j), id(k, j + 1), id(k + 1, j + 1)}, b[3] = {id(k, j), id(k + 1, j + 1), id(k + 1, j)};
      tris->InsertNextCell(3, a);
      tris->InsertNextCell(3, b);
      tags.push_back(tag_wall);
      tags.push_back(tag_wall);
    }
  // Caps: a fan about the centre point, outward.
  for (int end = 0; end < 2; ++end) {
    Vec3 c, t;
    path.at(end ? length : 0, &c, &t);
    const vtkIdType centre = pts->InsertNextPoint(c.data());
    const int k = end ? rings - 1 : 0;
    for (int j = 0; j < n; ++j) {
      const vtkIdType in[3] = {centre, id(k, j + 1), id(k, j)}, out[3] = {centre, id(k, j), id(k, j + 1)};
      tris->InsertNextCell(3, end ? out : in);
      tags.push_back(end ? spec.outlet_tag : spec.inlet_tag);
    }
  }
  Tube tube;
  tube.surface = vtkSmartPointer<vtkPolyData>::New();
  tube.surface->SetPoints(pts);
  tube.surface->SetPolys(tris);
  set_cell_tags(tube.surface, tags);
  set_boundary_names(tube.surface, {{1, "wall"}, {2, "inlet"}, {3, "outlet_1"}});
  set_length_unit(tube.surface, "m");
  tube.length = length;
  tube.centre = [path](double s) {
    Vec3 c, t;
    path.at(s, &c, &t);
    return c;
  };
  tube.tangent = [path](double s) {
    Vec3 c, t;
    path.at(s, &c, &t);
    return t;
  };
  return tube;
}

vtkSmartPointer<vtkPolyData> append_closed(vtkPolyData* a, vtkPolyData* b) {
  auto out = vtkSmartPointer<vtkPolyData>::New();
  auto pts = vtkSmartPointer<vtkPoints>::New();
  auto tris = vtkSmartPointer<vtkCellArray>::New();
  std::vector<int> tags = read_cell_tags(a, "a");
  for (vtkIdType i = 0; i < a->GetNumberOfPoints(); ++i) pts->InsertNextPoint(a->GetPoint(i));
  const vtkIdType offset = a->GetNumberOfPoints();
  for (vtkIdType i = 0; i < b->GetNumberOfPoints(); ++i) pts->InsertNextPoint(b->GetPoint(i));
  auto ids = vtkSmartPointer<vtkIdList>::New();
  for (vtkIdType c = 0; c < a->GetNumberOfCells(); ++c) {
    a->GetCellPoints(c, ids);
    tris->InsertNextCell(ids);
  }
  for (vtkIdType c = 0; c < b->GetNumberOfCells(); ++c) {
    b->GetCellPoints(c, ids);
    for (vtkIdType k = 0; k < ids->GetNumberOfIds(); ++k) ids->SetId(k, ids->GetId(k) + offset);
    tris->InsertNextCell(ids);
    tags.push_back(tag_wall);
  }
  out->SetPoints(pts);
  out->SetPolys(tris);
  set_cell_tags(out, tags);
  set_boundary_names(out, read_boundary_names(a));
  set_length_unit(out, "m");
  return out;
}

std::string write_temp(vtkPolyData* surface, const std::string& name) {
  const std::string path = ::testing::TempDir() + name;
  write_surface(surface, path);
  return path;
}

}  // namespace pulmo::landmarks::test

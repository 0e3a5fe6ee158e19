#include "synthetic_valve.hpp"

#include <cmath>
#include <fstream>

#include <gtest/gtest.h>
#include <vtkCellArray.h>
#include <vtkDataArray.h>
#include <vtkCellData.h>
#include <vtkDoubleArray.h>
#include <vtkFieldData.h>
#include <vtkIntArray.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>

#include "pipeline/tags.hpp"
#include "pipeline/units.hpp"
#include "pipeline/vtk_io.hpp"
#include "preprocess/valve-place/placement.hpp"

namespace pulmo::valve::synthetic {

namespace {
constexpr double deg = M_PI / 180;
}

double wall_radius(const RootShape& s, double z, double theta) {
  const double zz = (z - s.annulus_z - s.sinus_centre) / s.sinus_width;
  const double lobe = 0.5 * (1 + std::cos(3 * (theta - (s.commissure_deg + 60) * deg)));
  return s.radius + s.sinus_bulge * std::exp(-zz * zz) * lobe;
}

vtkSmartPointer<vtkPolyData> make_root(const RootShape& s) {
  vtkNew<vtkPoints> pts;
  pts->SetDataTypeToDouble();
  auto add = [&](const Vec3& local) { return pts->InsertNextPoint(s.to_patient(local).data()); };
  for (int j = 0; j < s.n_z; ++j) {
    const double z = s.length * j / (s.n_z - 1);
    for (int i = 0; i < s.n_theta; ++i) {
      const double t = 2 * M_PI * i / s.n_theta;
      const double r = wall_radius(s, z, t);
      add(Vec3(r * std::cos(t), r * std::sin(t), z));
    }
  }
  const vtkIdType c_in = add(Vec3(0, 0, 0)), c_out = add(Vec3(0, 0, s.length));
  vtkNew<vtkCellArray> polys;
  std::vector<int> tags;
  auto id = [&](int i, int j) { return vtkIdType(j * s.n_theta + (i % s.n_theta)); };
  for (int j = 0; j + 1 < s.n_z; ++j)
    for (int i = 0; i < s.n_theta; ++i) {
      const vtkIdType a[3] = {id(i, j), id(i + 1, j), id(i + 1, j + 1)};
      const vtkIdType b[3] = {id(i, j), id(i + 1, j + 1), id(i, j + 1)};
      polys->InsertNextCell(3, a);
      polys->InsertNextCell(3, b);
      tags.push_back(tag_wall);
      tags.push_back(tag_wall);
    }
  for (int i = 0; i < s.n_theta; ++i) {
    const vtkIdType a[3] = {c_in, id(i + 1, 0), id(i, 0)};
    const vtkIdType b[3] = {c_out, id(i, s.n_z - 1), id(i + 1, s.n_z - 1)};
    polys->InsertNextCell(3, a);
    tags.push_back(tag_inlet);
    polys->InsertNextCell(3, b);
    tags.push_back(tag_first_outlet);
  }
  auto root = vtkSmartPointer<vtkPolyData>::New();
  root->SetPoints(pts);
  root->SetPolys(polys);
  set_cell_tags(root, tags);
  set_length_unit(root, "m");
  return root;
}

vtkSmartPointer<vtkPolyData> make_test_valve(const TestValve& v, bool open_surface) {
  vtkNew<vtkPoints> pts;
  pts->SetDataTypeToDouble();
  vtkNew<vtkCellArray> polys;
  std::vector<int> leaflet, attach, free_edge;
  std::vector<Vec3> g;
  const int N = v.rows;
  for (int k = 0; k < 3; ++k) {
    const double centre = (v.commissure_deg + 60 + 120 * k) * deg;
    const vtkIdType first = pts->GetNumberOfPoints();
    auto index = [&](int i, int j) { return first + vtkIdType(i * (i + 1) / 2 + j); };
    for (int i = 0; i <= N; ++i)
      for (int j = 0; j <= i; ++j) {
        const double r = v.radius * i / N;
        const double phi = i == 0 ? centre : centre - 60 * deg + 120 * deg * j / i;
        const double f = std::cos(1.5 * (phi - centre));
        const double z = v.commissure_h * (1 - (r / v.radius) * f);
        const Vec3 closed(r * std::cos(phi), r * std::sin(phi), z);
        // Open: each leaflet swings up about its attachment line towards the wall.
        const double z_att = v.commissure_h * (1 - f);
        const double ro = v.radius - 0.15 * (v.radius - r);
        const Vec3 open(ro * std::cos(phi), ro * std::sin(phi), z_att + 0.55 * (v.radius - r));
        pts->InsertNextPoint((open_surface ? open : closed).data());
        g.push_back(open - closed);
        leaflet.push_back(k);
        attach.push_back(i == N);
        free_edge.push_back(j == 0 || j == i);
      }
    for (int i = 0; i < N; ++i)
      for (int j = 0; j <= i; ++j) {
        const vtkIdType a[3] = {index(i, j), index(i + 1, j), index(i + 1, j + 1)};
        polys->InsertNextCell(3, a);
        if (j < i) {
          const vtkIdType b[3] = {index(i, j), index(i + 1, j + 1), index(i, j + 1)};
          polys->InsertNextCell(3, b);
        }
      }
  }
  auto valve = vtkSmartPointer<vtkPolyData>::New();
  valve->SetPoints(pts);
  valve->SetPolys(polys);
  set_length_unit(valve, "mm");
  if (open_surface) return valve;
  auto int_array = [&](const char* name, const std::vector<int>& values) {
    vtkNew<vtkIntArray> a;
    a->SetName(name);
    for (int x : values) a->InsertNextValue(x);
    valve->GetPointData()->AddArray(a);
  };
  int_array("LeafletId", leaflet);
  int_array("Attachment", attach);
  int_array("FreeEdge", free_edge);
  vtkNew<vtkDoubleArray> ga;
  ga->SetName("OpenDisplacement");
  ga->SetNumberOfComponents(3);
  for (const auto& d : g) ga->InsertNextTuple(d.data());
  valve->GetPointData()->AddArray(ga);
  orient_downstream(valve, Vec3::UnitZ());
  vtkNew<vtkDoubleArray> sv, sr;
  sv->SetName("StentVertices");
  sv->SetNumberOfComponents(3);
  for (int j = 0; j < 6; ++j) {
    const double a = (v.commissure_deg + 60 * j) * deg;
    const Vec3 p(v.radius * std::cos(a), v.radius * std::sin(a), v.stent_h);
    sv->InsertNextTuple(p.data());
  }
  sr->SetName("StentRing");
  sr->SetNumberOfComponents(3);
  for (int j = 0; j < 72; ++j) {
    const double a = 2 * M_PI * j / 72;
    const Vec3 p(v.radius * std::cos(a), v.radius * std::sin(a), v.stent_h);
    sr->InsertNextTuple(p.data());
  }
  valve->GetFieldData()->AddArray(sv);
  valve->GetFieldData()->AddArray(sr);
  return valve;
}

nlohmann::json make_landmarks(const RootShape& s, const TestValve& v, double noise, unsigned seed, Truth* truth) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  const double scale = s.radius / (v.radius * 1e-3);
  const double z_ring = s.annulus_z + v.stent_h * 1e-3 * scale;
  const double z_comm = s.annulus_z + v.commissure_h * 1e-3 * scale;
  auto wall_point = [&](double z, double a_deg) {
    const double a = a_deg * deg, r = wall_radius(s, z, a);
    return s.to_patient(Vec3(r * std::cos(a), r * std::sin(a), z));
  };
  auto jitter = [&](const Vec3& p) {
    Vec3 d(normal(rng), normal(rng), normal(rng));
    return Vec3(p + d * noise / std::sqrt(3.0));
  };
  auto mm = [](const Vec3& p) { return nlohmann::json::array({p.x() * 1e3, p.y() * 1e3, p.z() * 1e3}); };
  nlohmann::json j;
  j["unit"] = "mm";
  for (int k = 0; k < 6; ++k) j["stent_vertices"].push_back(mm(jitter(wall_point(z_ring, s.commissure_deg + 60 * k))));
  for (int k = 0; k < 3; ++k) j["commissures"].push_back(mm(jitter(wall_point(z_comm, s.commissure_deg + 120 * k))));
  const Vec3 axis = s.to_patient.R * Vec3::UnitZ();
  Vec3 e1, e2;
  plane_basis(axis, e1, e2);
  const double tilt = noise / s.radius / std::sqrt(2.0);
  const Vec3 n = (axis + tilt * (normal(rng) * e1 + normal(rng) * e2)).normalized();
  const Vec3 centre = s.to_patient(Vec3(0, 0, z_ring));
  j["ring_plane"] = {{"point", mm(jitter(centre))}, {"normal", {n.x(), n.y(), n.z()}}};
  if (truth) {
    truth->centre = centre;
    truth->axis = axis;
    for (int k = 0; k < 3; ++k) truth->commissure_deg[k] = s.commissure_deg + 120 * k;
    truth->angle_reference = s.to_patient.R * Vec3::UnitX();
    truth->ring_height = z_ring - s.annulus_z;
  }
  return j;
}

double azimuth_deg(const Truth& t, const Vec3& x) {
  const Vec3 d = x - t.centre;
  const Vec3 e1 = (t.angle_reference - t.angle_reference.dot(t.axis) * t.axis).normalized();
  const Vec3 e2 = t.axis.cross(e1);
  return std::atan2(d.dot(e2), d.dot(e1)) / deg;
}

std::string write_temp(vtkPolyData* data, const std::string& name) {
  const std::string path = ::testing::TempDir() + "valve-place-" + name;
  write_surface(data, path);
  return path;
}

std::string write_temp_text(const std::string& text, const std::string& name) {
  const std::string path = ::testing::TempDir() + "valve-place-" + name;
  std::ofstream(path) << text;
  return path;
}

}  // namespace pulmo::valve::synthetic

#include <vtkCleanPolyData.h>
#include <vtkFeatureEdges.h>
#include <vtkIdList.h>
#include <vtkStripper.h>

#include "pipeline/atomic_file.hpp"

namespace pulmo::valve::synthetic {

nlohmann::json read_json(const std::string& path) { return nlohmann::json::parse(read_text_file(path)); }

vtkSmartPointer<vtkPolyData> cap_synthetic_artery(const std::string& open_path, const nlohmann::json& truth) {
  vtkNew<vtkCleanPolyData> clean;
  clean->SetInputData(read_surface(open_path));
  clean->Update();
  auto surface = vtkSmartPointer<vtkPolyData>::New();
  surface->DeepCopy(clean->GetOutput());
  vtkNew<vtkFeatureEdges> edges;
  edges->SetInputData(surface);
  edges->BoundaryEdgesOn();
  edges->FeatureEdgesOff();
  edges->NonManifoldEdgesOff();
  edges->ManifoldEdgesOff();
  vtkNew<vtkStripper> strip;
  strip->SetInputConnection(edges->GetOutputPort());
  strip->JoinContiguousSegmentsOn();
  strip->Update();
  vtkPolyData* loops = strip->GetOutput();
  std::vector<int> tags(size_t(surface->GetNumberOfCells()), tag_wall);
  vtkNew<vtkCellArray> polys;
  polys->DeepCopy(surface->GetPolys());
  vtkPoints* pts = surface->GetPoints();
  vtkNew<vtkIdList> ids;
  loops->GetLines()->InitTraversal();
  while (loops->GetLines()->GetNextCell(ids)) {
    std::vector<vtkIdType> loop;
    Vec3 c = Vec3::Zero();
    for (vtkIdType k = 0; k < ids->GetNumberOfIds(); ++k) {
      double* p = loops->GetPoint(ids->GetId(k));
      const vtkIdType id = surface->FindPoint(p);
      if (!loop.empty() && (id == loop.front() || id == loop.back())) continue;
      loop.push_back(id);
      c += Vec3(p[0], p[1], p[2]);
    }
    c /= double(loop.size());
    int tag = tag_first_outlet, best = -1;
    double best_d = 1e30;
    for (size_t b = 0; b < truth["boundaries"].size(); ++b) {
      const auto& jc = truth["boundaries"][b]["centre"];
      const double d = (Vec3(jc[0], jc[1], jc[2]) - c).norm();
      if (d < best_d) {
        best_d = d;
        best = int(b);
      }
    }
    tag = best == 0 ? tag_inlet : tag_first_outlet + best - 1;
    const vtkIdType centre = pts->InsertNextPoint(c.data());
    for (size_t k = 0; k < loop.size(); ++k) {
      const vtkIdType tri[3] = {centre, loop[k], loop[(k + 1) % loop.size()]};
      polys->InsertNextCell(3, tri);
      tags.push_back(tag);
    }
  }
  surface->SetPolys(polys);
  set_cell_tags(surface, tags);
  scale_to_metres(surface, 1e-3);
  return surface;
}

Points carried_open_displacement(const ValveTemplate& tpl, const Placement& placement) {
  Points carried;
  vtkDataArray* g = tpl.surface->GetPointData()->GetArray("OpenDisplacement");
  for (vtkIdType i = 0; i < g->GetNumberOfTuples(); ++i) {
    Vec3 d;
    g->GetTuple(i, d.data());
    carried.push_back(placement.transform.linear(d));
  }
  return carried;
}

}  // namespace pulmo::valve::synthetic

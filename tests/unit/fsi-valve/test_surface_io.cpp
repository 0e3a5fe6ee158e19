// read_valve_surface: round trip through valve.vtp, and one clear InputError naming the
// file for each kind of bad valve.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <functional>
#include <string>
#include <unistd.h>

#include <vtkCellArray.h>
#include <vtkDataArray.h>
#include <vtkFieldData.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>

#include "pipeline/errors.hpp"
#include "pipeline/units.hpp"
#include "pipeline/vtk_io.hpp"
#include "solver/fsi/valve/valve_dynamics.hpp"
#include "pipeline/valve/valve_geometry.hpp"
#include "test_meshes.hpp"

using namespace pulmo::fsi::valve;
using namespace pulmo::valve_geometry;
namespace t = pulmo::valve_geometry::test;
namespace fs = std::filesystem;

namespace {

class ValveFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("pulmo-fsi-valve-" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  // Writes the valve after `edit` changed its polydata, reads it back, returns the error.
  std::string error_after(const std::string& name, const std::function<void(vtkPolyData*)>& edit,
                          bool need_g = true) {
    auto data = valve_polydata(t::three_leaflets(0.012, 6, 6, 5e-4), 0.0);
    edit(data);
    const std::string file = path(name);
    pulmo::write_surface(data, file);
    try {
      read_valve_surface(file, need_g);
    } catch (const pulmo::InputError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find(file), std::string::npos) << "message does not name the file: " << m;
      return m;
    }
    return "";
  }
  fs::path dir_;
};

}  // namespace

TEST_F(ValveFiles, RoundTrip) {
  auto s = t::three_leaflets(0.012, 6, 6, 5e-4);
  write_valve_surface(s, 0.0, path("valve.vtp"));
  const ValveSurface r = read_valve_surface(path("valve.vtp"), true);
  ASSERT_EQ(r.closed_points.size(), s.closed_points.size());
  ASSERT_EQ(r.triangles.size(), s.triangles.size());
  EXPECT_EQ(r.source, path("valve.vtp"));
  for (size_t i = 0; i < s.closed_points.size(); ++i) {
    EXPECT_EQ(r.closed_points[i], s.closed_points[i]);
    EXPECT_EQ(r.opening_field[i], s.opening_field[i]);
    EXPECT_EQ(r.leaflet_id[i], s.leaflet_id[i]);
    EXPECT_EQ(r.free_edge[i], s.free_edge[i]);
    EXPECT_EQ(r.attachment[i], s.attachment[i]);
    EXPECT_NEAR(r.closed_normals[i].z(), 1.0, 1e-12);
  }
  EXPECT_EQ(r.triangles, s.triangles);
  // The valve at c = 1 written for output: points moved, LengthUnit m.
  write_valve_surface(s, 1.0, path("open.vtp"));
  auto open = pulmo::read_surface(path("open.vtp"));
  EXPECT_EQ(pulmo::length_unit_of(open).value_or(""), "m");
  double p[3];
  open->GetPoint(5, p);
  EXPECT_NEAR((Eigen::Vector3d(p) - (s.closed_points[5] + s.opening_field[5])).norm(), 0, 1e-15);
}

TEST_F(ValveFiles, TrianglesAreReWoundToAgreeWithNormals) {
  auto s = t::three_leaflets(0.012, 6, 6, 5e-4);
  auto data = valve_polydata(s, 0.0);
  // Reverse every other triangle's winding; the point Normals still say +z.
  auto polys = vtkSmartPointer<vtkCellArray>::New();
  for (size_t k = 0; k < s.triangles.size(); ++k) {
    const auto& tri = s.triangles[k];
    const vtkIdType ids[3] = {tri[0], k % 2 ? tri[2] : tri[1], k % 2 ? tri[1] : tri[2]};
    polys->InsertNextCell(3, ids);
  }
  data->SetPolys(polys);
  pulmo::write_surface(data, path("mixed.vtp"));
  const ValveSurface r = read_valve_surface(path("mixed.vtp"), true);
  EXPECT_EQ(r.triangles, s.triangles);
  ValveLevelSet ls(r);
  EXPECT_GT(ls.evaluate({0.003, 0.004, 0.001}, 2e-3).phi, 0);  // downstream is +z
}

TEST_F(ValveFiles, MissingFile) {
  EXPECT_THROW(read_valve_surface(path("nope.vtp"), true), pulmo::InputError);
}

TEST_F(ValveFiles, MissingArrays) {
  for (const char* name : {"LeafletId", "Attachment", "FreeEdge", "OpenDisplacement"}) {
    const std::string m = error_after(std::string("no-") + name + ".vtp",
                                      [&](vtkPolyData* d) { d->GetPointData()->RemoveArray(name); });
    EXPECT_NE(m.find(name), std::string::npos) << m;
  }
  const std::string m = error_after("no-normals.vtp", [](vtkPolyData* d) {
    d->GetPointData()->SetNormals(nullptr);
    d->GetPointData()->RemoveArray("Normals");
  });
  EXPECT_NE(m.find("Normals"), std::string::npos) << m;
  // OpenDisplacement is optional where the valve never moves.
  EXPECT_EQ(error_after("no-g-ok.vtp", [](vtkPolyData* d) { d->GetPointData()->RemoveArray("OpenDisplacement"); },
                        false),
            "");
}

TEST_F(ValveFiles, ZeroOpeningField) {
  const std::string m = error_after("zero-g.vtp", [](vtkPolyData* d) {
    auto* g = d->GetPointData()->GetArray("OpenDisplacement");
    for (vtkIdType i = 0; i < g->GetNumberOfTuples(); ++i) g->SetTuple3(i, 0, 0, 0);
  });
  EXPECT_NE(m.find("zero everywhere"), std::string::npos) << m;
}

TEST_F(ValveFiles, NonFiniteValues) {
  const std::string m = error_after("nan-point.vtp", [](vtkPolyData* d) {
    d->GetPoints()->SetPoint(3, std::nan(""), 0, 0);
  });
  EXPECT_NE(m.find("finite"), std::string::npos) << m;
  const std::string g = error_after("nan-g.vtp", [](vtkPolyData* d) {
    d->GetPointData()->GetArray("OpenDisplacement")->SetTuple3(2, 0, std::nan(""), 0);
  });
  EXPECT_NE(g.find("OpenDisplacement"), std::string::npos) << g;
}

TEST_F(ValveFiles, NonTriangles) {
  const std::string m = error_after("quad.vtp", [](vtkPolyData* d) {
    const vtkIdType quad[4] = {0, 1, 8, 7};
    d->GetPolys()->InsertNextCell(4, quad);
  });
  EXPECT_NE(m.find("only triangles"), std::string::npos) << m;
}

TEST_F(ValveFiles, UnitsAndSize) {
  const std::string mm = error_after("mm.vtp", [](vtkPolyData* d) { pulmo::set_length_unit(d, "mm"); });
  EXPECT_NE(mm.find("'mm'"), std::string::npos) << mm;
  // A valve in millimetres without a unit key: 24 "metres" across.
  const std::string big = error_after("big.vtp", [](vtkPolyData* d) {
    d->GetFieldData()->RemoveArray("LengthUnit");
    for (vtkIdType i = 0; i < d->GetNumberOfPoints(); ++i) {
      double p[3];
      d->GetPoint(i, p);
      d->GetPoints()->SetPoint(i, 1000 * p[0], 1000 * p[1], 1000 * p[2]);
    }
  });
  EXPECT_NE(big.find("implausible"), std::string::npos) << big;
}

TEST_F(ValveFiles, InconsistentNormals) {
  // Flip the Normals of one leaflet's half: neighbouring triangles then face opposite ways.
  const std::string m = error_after("flipped.vtp", [](vtkPolyData* d) {
    auto* n = d->GetPointData()->GetArray("Normals");
    for (vtkIdType i = 0; i < d->GetNumberOfPoints(); ++i) {
      double p[3];
      d->GetPoint(i, p);
      if (p[0] > 0.004) n->SetTuple3(i, 0, 0, -1);
    }
  });
  EXPECT_NE(m.find("consistently oriented"), std::string::npos) << m;
}

TEST_F(ValveFiles, DegenerateTriangle) {
  const std::string m = error_after("degenerate.vtp", [](vtkPolyData* d) {
    const vtkIdType flat[3] = {0, 1, 1};
    d->GetPolys()->InsertNextCell(3, flat);
  });
  EXPECT_NE(m.find("degenerate"), std::string::npos) << m;
}

// The synthetic valve template of pulmo-synth (its golden output, in mm): read through the
// same checks after conversion to metres, and the facts the ODE's signs rest on: g.n > 0
// (the leaflets move downstream as they open) and the sign of H - H-hat at c = 1.
TEST(ValveTemplate, SynthTemplateReadsAndItsOpeningMovesDownstream) {
  const std::string file = std::string(PULMO_SOURCE_DIR) + "/tests/golden/synth/valve-coarse/expected/template.vtp";
  if (!fs::exists(file)) GTEST_SKIP() << file << " is not there";
  auto data = pulmo::read_surface(file);
  pulmo::scale_to_metres(data, pulmo::metres_per(pulmo::length_unit_of(data).value_or("mm"), file),
                         {"OpenDisplacement"});
  const ValveSurface s = valve_surface_from_polydata(data, file, true);
  ValveLevelSet ls(s);
  double gn = 0, g_abs = 0;
  for (size_t i = 0; i < s.closed_points.size(); ++i) {
    gn += s.opening_field[i].dot(ls.vertex_normals()[i]);
    g_abs += s.opening_field[i].norm();
  }
  ls.update(1.0);
  double dh = 0, weight = 0;
  for (size_t i = 0; i < s.closed_points.size(); ++i) {
    EXPECT_TRUE(std::isfinite(ls.vertex_curvature()[i]));
    if (s.free_edge[i] || s.attachment[i]) continue;
    dh += ls.vertex_curvature()[i] - ls.reference_vertex_curvature()[i];
    weight += 1;
  }
  std::printf("[template] %zu triangles: mean g.n / mean |g| = %.3f; mean (H - H_hat) at c = 1 over "
              "interior vertices = %.1f 1/m; area closed %.3g m^2, open %.3g m^2\n",
              s.triangles.size(), gn / g_abs, dh / weight, ValveLevelSet(s).area(), ls.area());
  std::printf("[template] int_Gamma (H - H_hat) dA at c = 1: %.4g m; int_Gamma g.n dA at c = 0: %.4g m^3\n",
              elastic_surface_integral(ls, 0.0), opening_flux_surface_integral(ValveLevelSet(s)));
  EXPECT_GT(gn, 0.1 * g_abs);
  EXPECT_GT(opening_flux_surface_integral(ValveLevelSet(s)), 0);
}

// pulmo-surface library tests: capping, tags, remeshing, sizing, clipping, extensions,
// repairs, on synthetic tubes (analytic volumes) and on the SimVascular surfaces of
// ../shared/data with their caps removed (the removed caps are the reference).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <numeric>
#include <random>

#include <gtest/gtest.h>
#include <vtkCellData.h>
#include <vtkDataArray.h>
#include <vtkDoubleArray.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>

#include "pipeline/errors.hpp"
#include "pipeline/tags.hpp"
#include "pipeline/units.hpp"
#include "pipeline/vtk_io.hpp"
#include "preprocess/surface/ends.hpp"
#include "preprocess/surface/quality.hpp"
#include "preprocess/surface/repair.hpp"
#include "preprocess/surface/surface.hpp"
#include "tubes.hpp"

namespace pulmo::surface::test {

void write_mesh(const TriMesh& m, const std::string& path, const std::string& unit) {
  write_surface(with_unit(m, unit), path);
}

vtkSmartPointer<vtkPolyData> with_unit(const TriMesh& m, const std::string& unit) {
  auto p = to_polydata(m);
  if (!unit.empty()) set_length_unit(p, unit);
  return p;
}

namespace {

const std::string shared_data = std::string(PULMO_SOURCE_DIR) + "/../shared/data";
const std::string demo_vtp = shared_data + "/sv-demo-aorta-iliac/demo.vtp";
const std::string bifurcation_vtp = shared_data + "/sv-simple-bifurcation/bifurcation.vtp";
// The in-repository stand-in (tests/golden/inputs/README.md): a capped Y in cm with
// SimVascular's ModelFaceID numbering (3 inflow, 4 and 5 outlets); runs in every clone.
const std::string synthetic_y_vtp = std::string(PULMO_SOURCE_DIR) + "/tests/golden/inputs/synthetic-y-cm.vtp";

SurfaceConfig config_without_remeshing(const std::string& unit = "") {
  Parameters p;
  declare_surface_parameters(p);
  p.set("remesh/enabled", "false", "test");
  SurfaceConfig c = read_surface_config(p);
  c.length_unit_cli = unit;
  return c;
}

SurfaceConfig config_with(const std::vector<std::pair<std::string, std::string>>& sets, const std::string& unit = "") {
  Parameters p;
  declare_surface_parameters(p);
  for (const auto& [k, v] : sets) p.set(k, v, "test");
  SurfaceConfig c = read_surface_config(p);
  c.length_unit_cli = unit;
  return c;
}

std::map<int, Vec3> cap_centroids(const SurfaceResult& r) {
  std::map<int, Vec3> out;
  for (const CapInfo& c : r.caps) out[c.tag] = c.centroid;
  return out;
}

double tag_area(const TriMesh& m, int tag) {
  double a = 0;
  for (size_t t = 0; t < m.tris.size(); ++t)
    if (m.tags[t] == tag) a += triangle_area(m, static_cast<int>(t));
  return a;
}

void expect_watertight(const TriMesh& m) {
  EXPECT_TRUE(boundary_loops(m, "test").empty());
  MessageUnit mu;
  EXPECT_NO_THROW(require_manifold(m, mu, ""));
  EXPECT_GT(enclosed_volume(m, {}), 0.0);
}

TriMesh shuffled(const TriMesh& m, unsigned seed) {
  std::mt19937 rng(seed);
  TriMesh s = m;
  std::vector<int> perm(m.points.size());
  std::iota(perm.begin(), perm.end(), 0);
  std::shuffle(perm.begin(), perm.end(), rng);
  for (size_t i = 0; i < perm.size(); ++i) s.points[perm[i]] = m.points[i];
  for (Tri& f : s.tris)
    for (int& v : f) v = perm[v];
  std::vector<size_t> order(m.tris.size());
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), rng);
  TriMesh t = s;
  for (size_t i = 0; i < order.size(); ++i) {
    t.tris[i] = s.tris[order[i]];
    // Rotate the corners too: the first point of a triangle carries no meaning.
    std::rotate(t.tris[i].begin(), t.tris[i].begin() + static_cast<long>(i % 3), t.tris[i].end());
  }
  return t;
}

// Per-triangle tags keyed by rounded centroid: equal for two meshes of the same triangles.
std::map<std::array<long, 3>, int> tags_by_centroid(const TriMesh& m) {
  std::map<std::array<long, 3>, int> out;
  for (size_t t = 0; t < m.tris.size(); ++t) {
    const Tri& f = m.tris[t];
    const Vec3 c = (m.points[f[0]] + m.points[f[1]] + m.points[f[2]]) / 3.0 * 1e7;
    out[{std::lround(c.x()), std::lround(c.y()), std::lround(c.z())}] = m.tags[t];
  }
  return out;
}

bool have_shared_data() { return std::filesystem::exists(demo_vtp) && std::filesystem::exists(bifurcation_vtp); }

// The surface without its cap cells, and the reference caps (tag -> area, centroid).
struct Reference {
  vtkSmartPointer<vtkPolyData> open;
  double volume = 0;
  std::vector<std::pair<double, Vec3>> caps;  // area, centroid [file unit]
};

Reference open_reference(const std::string& file, const std::vector<int>& cap_ids) {
  Reference r;
  auto full = read_surface(file);
  TriMesh all = from_polydata(full, file);
  vtkDataArray* ids = full->GetCellData()->GetArray("ModelFaceID");
  for (int id : cap_ids) {
    double a = 0;
    Vec3 c = Vec3::Zero();
    for (size_t t = 0; t < all.tris.size(); ++t)
      if (static_cast<int>(ids->GetTuple1(static_cast<vtkIdType>(t))) == id) {
        const double at = triangle_area(all, static_cast<int>(t));
        const Tri& f = all.tris[t];
        a += at;
        c += at * (all.points[f[0]] + all.points[f[1]] + all.points[f[2]]) / 3.0;
      }
    r.caps.emplace_back(a, c / a);
  }
  r.volume = std::abs(enclosed_volume(all, {}));
  r.open = full;
  return r;
}

}  // namespace

TEST(SurfaceTube, CappingIsWatertightAndExact) {
  const double r = 0.005, l = 0.04;
  const int n = 48;
  TriMesh tube = make_tube(r, l, n, 21);
  auto c = config_without_remeshing();
  const auto res = process_surface(with_unit(tube, "m"), "tube", c);
  expect_watertight(res.mesh);
  EXPECT_NEAR(enclosed_volume(res.mesh, {}), prism_volume(r, l, n), 1e-12 * prism_volume(r, l, n));
  ASSERT_EQ(res.caps.size(), 2u);
  for (const CapInfo& cap : res.caps) EXPECT_NEAR(cap.area, polygon_area(r, n), 1e-12);
  // Equal areas: the tie goes to the smaller centroid coordinate (x, y equal: z).
  EXPECT_NEAR(res.caps[0].centroid.z(), 0.0, 1e-12);
  EXPECT_EQ(res.caps[0].tag, tag_inlet);
  EXPECT_NEAR(res.caps[0].normal.z(), -1.0, 1e-12);  // outward
}

TEST(SurfaceTube, InletPointChoosesTheCap) {
  TriMesh tube = make_tube(0.005, 0.04, 32, 11);
  auto c = config_without_remeshing();
  c.tags.inlet_point = Vec3(0, 0, 0.05);
  const auto res = process_surface(with_unit(tube, "m"), "tube", c);
  EXPECT_NEAR(res.caps[0].centroid.z(), 0.04, 1e-12);
}

TEST(SurfaceTube, MillimetreInputIsScaled) {
  TriMesh tube = make_tube(5, 40, 32, 11);  // mm
  auto c = config_without_remeshing("mm");
  const auto res = process_surface(with_unit(tube, ""), "tube", c);
  EXPECT_NEAR(enclosed_volume(res.mesh, {}), prism_volume(0.005, 0.04, 32), 1e-15);
  EXPECT_EQ(res.report["length_unit_assumed"], "mm");
}

TEST(SurfaceTube, RemeshingToAConstantLength) {
  const double r = 0.005, l = 0.04, h = 0.0015;
  TriMesh tube = make_tube(r, l, 96, 41);
  auto c = config_with({{"remesh/edge_length", "0.0015"}});
  const auto res = process_surface(with_unit(tube, "m"), "tube", c);
  expect_watertight(res.mesh);
  const auto q = quality_report(res.mesh);
  EXPECT_GT(q["quality"]["min"].get<double>(), 0.5);
  EXPECT_GT(q["quality"]["mean"].get<double>(), 0.9);
  EXPECT_NEAR(q["edge_length"]["ratio_to_target"]["mean"].get<double>(), 1.0, 0.15);
  EXPECT_GT(q["edge_length"]["ratio_to_target"]["fraction_within_0.8_1.33"].get<double>(), 0.9);
  EXPECT_NEAR(q["edge_length"]["mean"].get<double>(), h, 0.15 * h);
  // Chords of length e on the circle lose (e/r)^2 / 6 of the area: with e <= 4/3 h at
  // most 2.7 % here, and never a gain.
  const double chord_loss = std::pow(4.0 / 3.0 * h / r, 2) / 6.0;
  EXPECT_LT(enclosed_volume(res.mesh, {}), M_PI * r * r * l);
  EXPECT_GT(enclosed_volume(res.mesh, {}), (1 - chord_loss) * M_PI * r * r * l);
  // Rims stay sharp and caps flat: every cap point lies in its end plane.
  for (size_t t = 0; t < res.mesh.tris.size(); ++t) {
    if (res.mesh.tags[t] == tag_wall) continue;
    const double z0 = res.mesh.tags[t] == tag_inlet ? 0.0 : l;
    for (int v : res.mesh.tris[t]) EXPECT_NEAR(res.mesh.points[v].z(), z0, 1e-12);
  }
  EXPECT_LT(tag_area(res.mesh, tag_inlet), M_PI * r * r);
  EXPECT_GT(tag_area(res.mesh, tag_inlet), (1 - chord_loss) * M_PI * r * r);
}

TEST(SurfaceTube, SizingFromAPointArray) {
  // vmtk's `edgelength` convention: the target length in the input's unit, here mm,
  // growing linearly from 1 mm at z = 0 to 3 mm at z = 60 mm.
  TriMesh tube = make_tube(6, 60, 96, 61);
  auto poly = with_unit(tube, "mm");
  auto h = vtkSmartPointer<vtkDoubleArray>::New();
  h->SetName("edgelength");
  for (const Vec3& p : tube.points) h->InsertNextValue(1.0 + 2.0 * p.z() / 60.0);
  poly->GetPointData()->AddArray(h);
  auto c = config_with({{"remesh/sizing", "array"}, {"remesh/min_rim_edges", "3"}});
  const auto res = process_surface(poly, "tube", c);
  expect_watertight(res.mesh);
  const auto q = quality_report(res.mesh);
  EXPECT_NEAR(q["edge_length"]["ratio_to_target"]["mean"].get<double>(), 1.0, 0.15);
  EXPECT_NEAR(q["target_edge_length"]["min"].get<double>(), 1e-3, 0.05e-3);
  EXPECT_NEAR(q["target_edge_length"]["max"].get<double>(), 3e-3, 0.1e-3);
  // Mean wall edge length near each end against the target there.
  double lo = 0, hi = 0;
  int nlo = 0, nhi = 0;
  for (const Tri& f : res.mesh.tris)
    for (int k = 0; k < 3; ++k) {
      const Vec3 a = res.mesh.points[f[k]], b = res.mesh.points[f[(k + 1) % 3]];
      const double z = 0.5 * (a.z() + b.z());
      if (z > 0.005 && z < 0.01) lo += (a - b).norm(), ++nlo;
      if (z > 0.05 && z < 0.055) hi += (a - b).norm(), ++nhi;
    }
  EXPECT_NEAR(lo / nlo, 1.25e-3, 0.2 * 1.25e-3);
  EXPECT_NEAR(hi / nhi, 2.75e-3, 0.2 * 2.75e-3);
}

TEST(SurfaceTube, SizingByDistanceFromTheValvePlane) {
  TriMesh tube = make_tube(0.008, 0.08, 96, 41);
  auto c = config_with({{"remesh/sizing", "valve_distance"},
                        {"remesh/valve_point", "0, 0, 0.04"},
                        {"remesh/valve_normal", "0, 0, 1"},
                        {"remesh/valve_edge_length", "0.0015"},
                        {"remesh/far_edge_length", "0.004"},
                        {"remesh/valve_half_width", "0.005"},
                        {"remesh/ramp_length", "0.015"}});
  const auto res = process_surface(with_unit(tube, "m"), "tube", c);
  expect_watertight(res.mesh);
  double near = 0, far = 0;
  int nn = 0, nf = 0;
  for (const Tri& f : res.mesh.tris)
    for (int k = 0; k < 3; ++k) {
      const Vec3 a = res.mesh.points[f[k]], b = res.mesh.points[f[(k + 1) % 3]];
      const double d = std::abs(0.5 * (a.z() + b.z()) - 0.04);
      if (d < 0.004) near += (a - b).norm(), ++nn;
      if (d > 0.021 && d < 0.035) far += (a - b).norm(), ++nf;
    }
  EXPECT_NEAR(near / nn, 0.0015, 0.2 * 0.0015);
  EXPECT_NEAR(far / nf, 0.004, 0.2 * 0.004);
  EXPECT_EQ(res.report["sizing"]["kind"], "valve_distance");
}

// The count prediction behind remesh/target_hexahedra: on a capped prism along the valve
// normal the integral of h^-3 is the section area times a 1D integral, done here by a
// fine midpoint rule, independently of the closed form in sizing.cpp.
TEST(SurfaceSizing, InverseCubeIntegralOnACappedPrism) {
  const double r = 0.008, length = 0.08;
  const int sides = 48;
  auto c = config_with({{"remesh/enabled", "false"}});
  const auto res = process_surface(with_unit(make_tube(r, length, sides, 21), "m"), "tube", c);
  ValveSizing s;
  s.point = Vec3(0, 0, 0.03);
  s.normal = Vec3(0, 0, 2);  // not unit: the integral must normalise it
  s.h_valve = 0.002, s.h_far = 0.006, s.fine_half_width = 0.01, s.ramp = 0.015;
  const double section = 0.5 * sides * r * r * std::sin(2 * M_PI / sides);
  const int n = 200000;
  double line = 0;
  for (int i = 0; i < n; ++i) {
    const double z = (i + 0.5) * length / n;
    line += std::pow(valve_distance_length(s, Vec3(0, 0, z)), -3) * length / n;
  }
  EXPECT_NEAR(inverse_cube_volume_integral(res.mesh, s) / (section * line), 1.0, 1e-6);
  EXPECT_NEAR(predicted_hexahedra(res.mesh, s), kHexahedraPerInverseCube * section * line,
              1e-6 * kHexahedraPerInverseCube * section * line);
}

TEST(SurfaceTube, FlowExtensionsAddTheirPrism) {
  const double r = 0.004, l = 0.03;
  const int n = 40;
  TriMesh tube = make_tube(r, l, n, 16);
  auto c = config_with({{"remesh/enabled", "false"}, {"extensions/ends", "outlets"}, {"extensions/length", "2"}});
  const auto res = process_surface(with_unit(tube, "m"), "tube", c);
  expect_watertight(res.mesh);
  const double d = 2 * std::sqrt(polygon_area(r, n) / M_PI);
  EXPECT_NEAR(enclosed_volume(res.mesh, {}), prism_volume(r, l + 2 * d, n), 1e-9 * prism_volume(r, l, n));
  // The outlet moved out by two diameters, the inlet stayed.
  EXPECT_NEAR(res.caps[0].centroid.z(), 0.0, 1e-12);
  EXPECT_NEAR(res.caps[1].centroid.z(), l + 2 * d, 1e-9);
}

TEST(SurfaceTube, SmoothingReportsItsVolumeChange) {
  TriMesh tube = make_tube(0.005, 0.04, 48, 41, 0.03);
  auto c = config_with({{"remesh/enabled", "false"}, {"smoothing/iterations", "30"}});
  const auto res = process_surface(with_unit(tube, "m"), "tube", c);
  const double change = res.report["smoothing"]["volume_change_rel"].get<double>();
  EXPECT_LT(std::abs(change), 0.03);
  // The capped volume is the smoothed one: the change reported is the change seen.
  const double before = res.report["smoothing"]["volume_before_m3"].get<double>();
  EXPECT_NEAR(enclosed_volume(res.mesh, {}), before * (1 + change), 1e-9 * before);
  // Noise is gone: radii closer to their mean.
  auto spread = [](const TriMesh& m) {
    double s = 0, s2 = 0;
    int k = 0;
    for (const Vec3& p : m.points) {
      if (p.z() < 0.002 || p.z() > 0.038) continue;
      const double rr = std::hypot(p.x(), p.y());
      s += rr, s2 += rr * rr, ++k;
    }
    return std::sqrt(s2 / k - (s / k) * (s / k));
  };
  EXPECT_LT(spread(res.mesh), 0.5 * spread(tube));
}

TEST(SurfaceRepair, SoupFlipsAndDuplicatesAreRepaired) {
  const double r = 0.005, l = 0.04;
  const int n = 32;
  TriMesh tube = make_tube(r, l, n, 11);
  // An STL-like soup: every triangle its own points; every fifth triangle flipped; one
  // triangle twice; one triangle with a repeated point.
  TriMesh soup;
  for (size_t t = 0; t < tube.tris.size(); ++t) {
    Tri f = tube.tris[t];
    if (t % 5 == 0) std::swap(f[1], f[2]);
    Tri g;
    for (int k = 0; k < 3; ++k) {
      soup.points.push_back(tube.points[f[k]]);
      g[k] = static_cast<int>(soup.points.size()) - 1;
    }
    soup.tris.push_back(g);
  }
  soup.tris.push_back(soup.tris[7]);
  soup.tris.push_back({0, 0, 1});
  soup.tags.assign(soup.tris.size(), 0);
  auto c = config_without_remeshing();
  const auto res = process_surface(with_unit(soup, "m"), "soup", c);
  EXPECT_EQ(res.report["repairs"]["merged_points"].get<int>(), static_cast<int>(3 * tube.tris.size() - tube.points.size()));
  EXPECT_EQ(res.report["repairs"]["degenerate_removed"].get<int>(), 1);
  EXPECT_EQ(res.report["repairs"]["duplicate_removed"].get<int>(), 1);
  EXPECT_EQ(res.report["repairs"]["orientation_flipped"].get<int>(), static_cast<int>((tube.tris.size() + 4) / 5));
  expect_watertight(res.mesh);
  EXPECT_NEAR(enclosed_volume(res.mesh, {}), prism_volume(r, l, n), 1e-12 * prism_volume(r, l, n));
}

TEST(SurfaceTags, OutletOrderRule) {
  LoopGeometry a, b;
  a.area = 2, b.area = 1;
  EXPECT_TRUE(outlet_before(a, b));
  b.area = 2;
  a.centroid = Vec3(1, 0, 0);
  b.centroid = Vec3(0, 5, 5);
  EXPECT_TRUE(outlet_before(b, a));  // tie on area: smaller x first
  EXPECT_FALSE(outlet_before(a, a));
}

// The caps dropped (ModelFaceID 3, 4, 5), the open surface shuffled: the same ids, with and
// without remeshing. Returns the remeshed cap centroids by tag.
std::map<int, Vec3> check_shuffled_ids(const std::string& file) {
  auto c = config_with({{"remesh/enabled", "false"}, {"input/drop_cells_array", "ModelFaceID"},
                        {"input/drop_cell_values", "3,4,5"}},
                       "cm");
  const Reference ref = open_reference(file, {3, 4, 5});
  const auto base = process_surface(ref.open, file, c);
  // Shuffle the open surface (caps already dropped, so the array is not needed).
  auto c2 = c;
  c2.drop_cells_array.clear();
  TriMesh open = from_polydata(ref.open, file);
  {
    vtkDataArray* ids = ref.open->GetCellData()->GetArray("ModelFaceID");
    TriMesh kept = open;
    kept.tris.clear();
    for (size_t t = 0; t < open.tris.size(); ++t)
      if (ids->GetTuple1(static_cast<vtkIdType>(t)) < 3) kept.tris.push_back(open.tris[t]);
    kept.tags.assign(kept.tris.size(), 0);
    remove_unused_points(kept);
    open = kept;
  }
  const auto expected = tags_by_centroid(base.mesh);
  for (unsigned seed : {1u, 2u, 3u}) {
    const auto res = process_surface(with_unit(shuffled(open, seed), ""), file + " shuffled", c2);
    EXPECT_EQ(tags_by_centroid(res.mesh), expected) << file << ", seed " << seed;
  }
  // With remeshing the triangles differ, the cap each id names does not.
  auto c3 = c2;
  c3.remesh = true;
  c3.sizing.h = 0.003;
  c3.sizing_auto = false;
  const auto r1 = process_surface(with_unit(open, ""), file, c3);
  const auto r2 = process_surface(with_unit(shuffled(open, 9), ""), file + " shuffled", c3);
  const auto c1 = cap_centroids(r1), cc2 = cap_centroids(r2);
  EXPECT_EQ(c1.size(), 3u) << file;
  for (const auto& [tag, x] : c1) EXPECT_LT((x - cc2.at(tag)).norm(), 1e-4) << file << ", tag " << tag;
  return c1;
}

TEST(SurfaceTags, ShuffledTrianglesGiveTheSameIds) {
  check_shuffled_ids(synthetic_y_vtp);
  if (!have_shared_data()) GTEST_SKIP() << "checked on " << synthetic_y_vtp << " only: no " << demo_vtp;
  const auto c1 = check_shuffled_ids(demo_vtp);
  // Outlets by decreasing area: the iliac (x > 0) is the larger.
  EXPECT_GT(c1.at(3).x(), 0.0);
}

TEST(SurfaceReference, CapsMatchTheRemovedOnes) {
  struct Case {
    std::string file, unit, values;
    std::vector<int> caps;
  };
  std::vector<Case> cases{Case{synthetic_y_vtp, "cm", "3,4,5", {3, 4, 5}}};
  if (have_shared_data()) {
    cases.push_back(Case{demo_vtp, "cm", "3,4,5", {3, 4, 5}});
    cases.push_back(Case{bifurcation_vtp, "mm", "1,3,4", {1, 3, 4}});
  }
  for (const Case& k : cases) {
    const Reference ref = open_reference(k.file, k.caps);
    auto c = config_with({{"remesh/enabled", "false"}, {"input/drop_cells_array", "ModelFaceID"},
                          {"input/drop_cell_values", k.values}},
                         k.unit);
    const auto res = process_surface(ref.open, k.file, c);
    expect_watertight(res.mesh);
    const double s = metres_per(k.unit, "test");
    EXPECT_NEAR(enclosed_volume(res.mesh, {}), ref.volume * s * s * s, 1e-3 * ref.volume * s * s * s) << k.file;
    ASSERT_EQ(res.caps.size(), 3u);
    for (const auto& [area, centroid] : ref.caps) {
      const CapInfo* best = nullptr;
      for (const CapInfo& cap : res.caps)
        if (!best || (cap.centroid - centroid * s).norm() < (best->centroid - centroid * s).norm()) best = &cap;
      EXPECT_NEAR(best->area, area * s * s, 0.01 * area * s * s) << k.file;
      EXPECT_LT((best->centroid - centroid * s).norm(), 0.02 * best->diameter) << k.file;
    }
  }
}

TEST(SurfaceClip, RealTreeClippedCappedAndRemeshed) {
  if (!have_shared_data()) GTEST_SKIP() << "no shared data";
  // The aorta-iliac model: the aorta and the iliac each cut about 2 cm above their
  // outlets (one by a plane, one by a branch clip from the bifurcation).
  const Reference ref = open_reference(demo_vtp, {3, 4, 5});
  auto c = config_with({{"input/drop_cells_array", "ModelFaceID"},
                        {"input/drop_cell_values", "3,4,5"},
                        {"clip/planes", "-0.0473, 0.0448, -0.180, -0.0086, 0.0078, -0.0196"},
                        {"clip/branches", "0.0180, 0.0340, -0.080, 0.0817, 0.0508, -0.1995, 0.1256"},
                        {"caps/expected_ends", "3"},
                        {"remesh/edge_length", "0.003"}},
                       "cm");
  const auto res = process_surface(ref.open, "demo", c);
  expect_watertight(res.mesh);
  ASSERT_EQ(res.caps.size(), 3u);
  ASSERT_EQ(res.report["clipping"].size(), 2u);
  for (const auto& clip : res.report["clipping"]) EXPECT_GT(clip["triangles_removed"].get<int>(), 0);
  EXPECT_LT(enclosed_volume(res.mesh, {}), 0.98 * ref.volume * 1e-6);
  EXPECT_GT(enclosed_volume(res.mesh, {}), 0.80 * ref.volume * 1e-6);
  // The outlets are the cut sections, about 1 cm across, and lie higher than before.
  for (size_t k = 1; k < res.caps.size(); ++k) {
    EXPECT_NEAR(res.caps[k].diameter, 0.0105, 0.003);
    EXPECT_GT(res.caps[k].centroid.z(), -0.195);
  }
  const auto q = quality_report(res.mesh);
  EXPECT_GT(q["quality"]["min"].get<double>(), 0.4);
}

TEST(SurfaceClip, SyntheticYClippedCappedAndRemeshed) {
  // The in-repository Y (cm, ModelFaceID caps): the LPA cut by a plane at its mid-section,
  // the RPA by a branch clip 20 mm from the bifurcation (tests/golden/surface/synthetic-y-cm).
  const Reference ref = open_reference(synthetic_y_vtp, {3, 4, 5});
  auto c = config_with({{"input/drop_cells_array", "ModelFaceID"},
                        {"input/drop_cell_values", "3,4,5"},
                        {"clip/planes", "0.01486, 0.05384, 0.14671, 0.114, 0.876, 0.468"},
                        {"clip/branches", "0.014477, 0.043756, 0.138451, 0.00075, 0.02368, 0.16203, 0.020"},
                        {"caps/expected_ends", "3"},
                        {"remesh/edge_length", "0.003"}},
                       "cm");
  const auto res = process_surface(ref.open, "synthetic Y", c);
  expect_watertight(res.mesh);
  ASSERT_EQ(res.caps.size(), 3u);
  ASSERT_EQ(res.report["clipping"].size(), 2u);
  for (const auto& clip : res.report["clipping"]) EXPECT_GT(clip["triangles_removed"].get<int>(), 0);
  EXPECT_LT(enclosed_volume(res.mesh, {}), 0.95 * ref.volume * 1e-6);
  EXPECT_GT(enclosed_volume(res.mesh, {}), 0.70 * ref.volume * 1e-6);
  // The outlets are the cut sections: the RPA's 17 mm and the LPA's 15-16 mm.
  EXPECT_NEAR(res.caps[1].diameter, 0.0174, 0.0015);
  EXPECT_NEAR(res.caps[2].diameter, 0.0161, 0.0015);
  const auto q = quality_report(res.mesh);
  EXPECT_GT(q["quality"]["min"].get<double>(), 0.4);
}

}  // namespace pulmo::surface::test

namespace pulmo::surface::test {

// A file without LengthUnit (an STL): the unit that makes the largest opening 4-40 mm
// across. The same 20 mm tube written in mm, cm and m numbers comes out the same.
TEST(SurfaceUnits, InferredFromTheLargestOpening) {
  for (const auto& [unit, scale] : std::vector<std::pair<std::string, double>>{{"mm", 1.0}, {"cm", 0.1}, {"m", 1e-3}}) {
    TriMesh tube = make_tube(10 * scale, 60 * scale, 32, 11);
    const auto res = process_surface(with_unit(tube, ""), "tube", config_without_remeshing());
    EXPECT_EQ(res.report["length_unit_assumed"], unit);
    EXPECT_NE(res.report["length_unit_source"].get<std::string>().find("inferred"), std::string::npos);
    EXPECT_NEAR(res.caps[0].diameter, 0.020, 0.001) << unit;
  }
  // A LengthUnit in the file, or --length-unit, is taken as it is.
  TriMesh tube = make_tube(10, 60, 32, 11);
  const auto given = process_surface(with_unit(tube, "mm"), "tube", config_without_remeshing());
  EXPECT_EQ(given.report["length_unit_source"], "the file's LengthUnit");
}

// A model exported capped (the synthetic Y, in cm with ModelFaceID and no LengthUnit):
// its three flat faces are the caps, found and dropped with no option, and the result is
// that of naming them (tests/golden/surface/synthetic-y-cm).
TEST(SurfaceReference, FlatFacesOfACappedModelAreItsCaps) {
  auto named = config_with({{"remesh/enabled", "false"}, {"input/drop_cells_array", "ModelFaceID"},
                            {"input/drop_cell_values", "3,4,5"}},
                           "cm");
  const auto full = read_surface(synthetic_y_vtp);
  const auto expected = process_surface(full, synthetic_y_vtp, named);
  const auto found = process_surface(full, synthetic_y_vtp, config_with({{"remesh/enabled", "false"}}));
  EXPECT_EQ(found.report["length_unit_assumed"], "cm");
  ASSERT_EQ(found.caps.size(), 3u);
  EXPECT_EQ(found.mesh.tris.size(), expected.mesh.tris.size());
  EXPECT_NEAR(enclosed_volume(found.mesh, {}), enclosed_volume(expected.mesh, {}), 1e-15);
  for (size_t k = 0; k < 3; ++k) EXPECT_NEAR((found.caps[k].centroid - expected.caps[k].centroid).norm(), 0.0, 1e-12);
  // Switched off, the closed model has no open end: refused as before.
  EXPECT_THROW(process_surface(full, synthetic_y_vtp, config_with({{"remesh/enabled", "false"},
                                                                    {"input/uncap_flat_faces", "false"}}, "cm")),
               pulmo::InputError);
}

}  // namespace pulmo::surface::test

// The valve placement checks against pulmo-synth's two patients (data/cases/patient-a|b) with
// the committed landmarks (0.5 mm noise): only this test reads truth.json. Each patient is
// placed twice: on a fine capped wall (pulmo-surface's defaults, or the test's fan capper)
// and on the coarse demo-resolution wall that `make patient RES=demo` gives pulmo-valve-place
// (data/patient-*-demo-surface.vtp, written by pulmo-surface with data/defaults/surface.demo.prm).
// On the demo wall the closest-point resizing folded 3 triangles of patient-b's valve next
// to a commissure, which pulmo-fsi refused: no triangle may fold, closed or open,
// and the normals must pass pulmo-fsi's own consistency test.
#include <array>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <tuple>
#include <utility>

#include <gtest/gtest.h>
#include <vtkDataArray.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>

#include "pipeline/vtk_io.hpp"
#include "preprocess/valve-place/opening.hpp"
#include "preprocess/valve-place/placement.hpp"
#include "preprocess/valve-place/valve_checks.hpp"
#include "synthetic_valve.hpp"

using namespace pulmo::valve;
using namespace pulmo::valve::synthetic;

namespace {

Vec3 vec(const nlohmann::json& j) { return Vec3(j[0].get<double>(), j[1].get<double>(), j[2].get<double>()); }

struct Errors {
  double centre_mm, axis_deg, commissure_deg, attachment_mm, max_sd_closed_mm, gap_mm;
};

Errors placement_errors(const Placement& p, const nlohmann::json& truth, const Lumen& lumen) {
  const auto& v = truth["valve"];
  const Vec3 centre = vec(v["centre"]) * 1e-3, axis = vec(v["axis"]).normalized(), ref = vec(v["angle_reference"]);
  const Vec3 e1 = (ref - ref.dot(axis) * axis).normalized(), e2 = axis.cross(e1);
  Errors e{};
  e.centre_mm = (p.centre - centre).norm() * 1e3;
  e.axis_deg = angle_between(p.axis, axis) * 180 / M_PI;
  for (const auto& c : p.commissures) {
    const Vec3 d = c - centre;
    const double az = std::atan2(d.dot(e2), d.dot(e1)) * 180 / M_PI;
    double best = 1e9;
    for (const auto& t : v["commissure_angles_deg"])
      best = std::min(best, std::abs(std::remainder(az - t.get<double>(), 360.0)));
    e.commissure_deg = std::max(e.commissure_deg, best);
  }
  e.attachment_mm = p.max_attachment_wall_distance * 1e3;
  e.max_sd_closed_mm = p.max_signed_distance * 1e3;
  e.gap_mm = widest_gap(p.valve, lumen, p.centre, p.axis, 5e-4) * 1e3;
  return e;
}

// The capped artery: pulmo-surface's output when that stage is built beside this test
// (the pipeline's own CAPPED input), else the test's simple fan capper.
vtkSmartPointer<vtkPolyData> capped_artery(const std::string& dir, const nlohmann::json& truth,
                                           const std::string& name) {
  const char* bin = std::getenv("PULMO_BIN");
  const std::string surface = std::string(bin ? bin : PULMO_BINARY_DIR "/bin") + "/pulmo-surface";
  if (std::ifstream(surface)) {
    const Vec3 inlet = vec(truth["boundaries"][0]["centre"]) * 1e-3;
    const std::string out = ::testing::TempDir() + "valve-place-capped-" + name + ".vtp";
    const std::string cmd = surface + " -q -i " + dir + "/artery-open.vtp -o " + out + " --inlet " +
                            std::to_string(inlet.x()) + "," + std::to_string(inlet.y()) + "," +
                            std::to_string(inlet.z());
    if (std::system(cmd.c_str()) == 0) {
      std::printf("%s: capped by pulmo-surface\n", name.c_str());
      return pulmo::read_surface(out);
    }
  }
  std::printf("%s: capped by the test's fan capper (no pulmo-surface)\n", name.c_str());
  return cap_synthetic_artery(dir + "/artery-open.vtp", truth);
}

// pulmo-fsi's test of a valve's normals (solver/fsi/valve/valve_surface_io.cpp): re-wind
// each triangle whose winding disagrees with the sum of its points' Normals, then count the
// interior edges that two triangles run through in the same direction.
int fsi_normal_clashes(vtkPolyData* valve, const Points& x, const Points& normals) {
  std::map<std::pair<vtkIdType, vtkIdType>, std::array<int, 2>> runs;
  for (Triangle t : triangles_of(valve)) {
    const Vec3& a = x[size_t(t[0])];
    const Vec3 winding = (x[size_t(t[1])] - a).cross(x[size_t(t[2])] - a);
    if (winding.dot(normals[size_t(t[0])] + normals[size_t(t[1])] + normals[size_t(t[2])]) < 0) std::swap(t[1], t[2]);
    for (int k = 0; k < 3; ++k) {
      const vtkIdType i = t[size_t(k)], j = t[size_t((k + 1) % 3)];
      ++runs[std::minmax(i, j)][i < j ? 0 : 1];
    }
  }
  int clashes = 0;
  for (const auto& [edge, r] : runs) clashes += r[0] + r[1] == 2 && r[0] != 1;
  return clashes;
}

Points stored_normals(vtkPolyData* valve) {
  vtkDataArray* n = valve->GetPointData()->GetArray("Normals");
  Points out(size_t(valve->GetNumberOfPoints()));
  for (vtkIdType i = 0; i < valve->GetNumberOfPoints(); ++i) n->GetTuple(i, out[size_t(i)].data());
  return out;
}

}  // namespace

// (patient, wall): wall "fine" is capped_artery(), "demo" the committed demo-resolution wall.
class SyntheticPatient : public ::testing::TestWithParam<std::tuple<std::string, std::string>> {};

TEST_P(SyntheticPatient, PlacementAndOpeningMeetTheIssueChecks) {
  const auto& [patient, wall] = GetParam();
  const std::string dir = std::string(PULMO_SOURCE_DIR) + "/data/cases/" + patient;
  const std::string tpl_path = std::string(PULMO_SOURCE_DIR) + "/data/valve/template.vtp";
  if (!std::ifstream(dir + "/truth.json") || !std::ifstream(tpl_path)) GTEST_SKIP() << "no pulmo-synth data";
  const auto truth = read_json(dir + "/truth.json");
  const std::string name = patient + " (" + wall + " wall)";
  auto capped = wall == "demo" ? pulmo::read_surface(std::string(PULMO_SOURCE_DIR) + "/tests/unit/valve-place/data/" +
                                                     patient + "-demo-surface.vtp")
                               : capped_artery(dir, truth, patient);
  const Lumen lumen(capped, "capped");
  const auto tpl = read_template(tpl_path, "", true);
  const Placement p = place_valve(tpl, lumen, read_landmarks(dir + "/landmarks.json", ""), {}, "capped", "landmarks");
  const Errors e = placement_errors(p, truth, lumen);
  std::printf("%s: centre %.3f mm, axis %.3f deg, commissures %.3f deg, attachment %.3f mm, max sd %.3f mm, "
              "gap %.3f mm, ICP RMS %.3f mm in %d iterations, scale %.4f\n",
              name.c_str(), e.centre_mm, e.axis_deg, e.commissure_deg, e.attachment_mm, e.max_sd_closed_mm,
              e.gap_mm, p.icp.rms * 1e3, p.icp.iterations, p.scale);
  EXPECT_LT(e.centre_mm, 0.5);
  EXPECT_LT(e.axis_deg, 2.0);
  EXPECT_LT(e.commissure_deg, 2.0);
  EXPECT_LT(e.attachment_mm, 0.3);
  EXPECT_LE(e.max_sd_closed_mm, 0.0);
  EXPECT_LT(e.gap_mm, 2.5);
  // No fold at all: none left in the valve, and none for the repair to undo either.
  std::printf("%s: %d folded triangle(s) of %lld (%d before the repair), %d pulmo-fsi normal clashes\n", name.c_str(),
              p.folded_triangles, static_cast<long long>(p.valve->GetNumberOfCells()), p.folded_before_repair,
              fsi_normal_clashes(p.valve, points_of(p.valve), stored_normals(p.valve)));
  EXPECT_EQ(p.folded_triangles, 0);
  EXPECT_EQ(p.folded_before_repair, 0);
  EXPECT_EQ(fsi_normal_clashes(p.valve, points_of(p.valve), stored_normals(p.valve)), 0);

  // Opening: nothing outside the lumen, orifice at least 60 % of the lumen area.
  vtkDataArray* g_t = tpl.surface->GetPointData()->GetArray("OpenDisplacement");
  Points carried;
  for (vtkIdType i = 0; i < g_t->GetNumberOfTuples(); ++i) {
    Vec3 g;
    g_t->GetTuple(i, g.data());
    carried.push_back(p.transform.linear(g));
  }
  const Opening o = open_valve(p.valve, carried, lumen, {}, name);
  vtkNew<vtkPolyData> open;
  open->DeepCopy(p.valve);
  Points y = points_of(p.valve);
  for (size_t i = 0; i < y.size(); ++i) y[i] += o.displacement[i];
  set_points(open, y);
  const double sd_open = max_signed_distance(y, lumen);
  const Orifice orifice = orifice_area(open, lumen, p.centre, p.axis, 2.5e-4);
  std::printf("%s: open max sd %.3f mm, orifice %.1f %% of %.1f mm^2; open: %d folded triangle(s) (%d before the "
              "repair), %d on the way (c = 1/4, 1/2, 3/4)\n", name.c_str(), sd_open * 1e3, 100 * orifice.fraction(),
              orifice.lumen_area * 1e6, o.folded_open, o.folded_before_repair, o.folded_midway);
  EXPECT_LE(sd_open, 0.0);
  EXPECT_GE(orifice.fraction(), 0.6);
  EXPECT_EQ(o.folded_open, 0);
  EXPECT_EQ(o.folded_before_repair, 0);
  EXPECT_EQ(fsi_normal_clashes(open, y, point_normals(open)), 0);
}

INSTANTIATE_TEST_SUITE_P(Patients, SyntheticPatient,
                         ::testing::Combine(::testing::Values("patient-a", "patient-b"),
                                            ::testing::Values("fine", "demo")),
                         [](const auto& case_info) {
                           std::string n = std::get<0>(case_info.param) + "_" + std::get<1>(case_info.param);
                           for (auto& c : n)
                             if (c == '-') c = '_';
                           return n;
                         });

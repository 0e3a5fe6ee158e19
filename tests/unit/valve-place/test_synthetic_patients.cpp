// The checks of issue 5 against pulmo-synth's two patients (data/cases/patient-a|b) with
// the committed landmarks (0.5 mm noise): only this test reads truth.json.
#include <cmath>
#include <cstdlib>
#include <fstream>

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

}  // namespace

class SyntheticPatient : public ::testing::TestWithParam<std::string> {};

TEST_P(SyntheticPatient, PlacementAndOpeningMeetTheIssueChecks) {
  const std::string dir = std::string(PULMO_SOURCE_DIR) + "/data/cases/" + GetParam();
  const std::string tpl_path = std::string(PULMO_SOURCE_DIR) + "/data/valve/template.vtp";
  if (!std::ifstream(dir + "/truth.json") || !std::ifstream(tpl_path)) GTEST_SKIP() << "no pulmo-synth data";
  const auto truth = read_json(dir + "/truth.json");
  auto capped = capped_artery(dir, truth, GetParam());
  const Lumen lumen(capped, "capped");
  const auto tpl = read_template(tpl_path, "", true);
  const Placement p = place_valve(tpl, lumen, read_landmarks(dir + "/landmarks.json", ""), {}, "capped", "landmarks");
  const Errors e = placement_errors(p, truth, lumen);
  std::printf("%s: centre %.3f mm, axis %.3f deg, commissures %.3f deg, attachment %.3f mm, max sd %.3f mm, "
              "gap %.3f mm, ICP RMS %.3f mm in %d iterations, scale %.4f\n",
              GetParam().c_str(), e.centre_mm, e.axis_deg, e.commissure_deg, e.attachment_mm, e.max_sd_closed_mm,
              e.gap_mm, p.icp.rms * 1e3, p.icp.iterations, p.scale);
  EXPECT_LT(e.centre_mm, 0.5);
  EXPECT_LT(e.axis_deg, 2.0);
  EXPECT_LT(e.commissure_deg, 2.0);
  EXPECT_LT(e.attachment_mm, 0.3);
  EXPECT_LE(e.max_sd_closed_mm, 0.0);
  EXPECT_LT(e.gap_mm, 2.5);
  // Known limitation: one or two triangles next to a commissure can fold (reported).
  EXPECT_LE(p.folded_triangles, 2);
  std::printf("%s: %d folded triangle(s) of %lld\n", GetParam().c_str(), p.folded_triangles,
              static_cast<long long>(p.valve->GetNumberOfCells()));

  // Opening: nothing outside the lumen, orifice at least 60 % of the lumen area.
  vtkDataArray* g_t = tpl.surface->GetPointData()->GetArray("OpenDisplacement");
  Points carried;
  for (vtkIdType i = 0; i < g_t->GetNumberOfTuples(); ++i) {
    Vec3 g;
    g_t->GetTuple(i, g.data());
    carried.push_back(p.transform.linear(g));
  }
  const Opening o = open_valve(p.valve, carried, lumen, {});
  vtkNew<vtkPolyData> open;
  open->DeepCopy(p.valve);
  Points y = points_of(p.valve);
  for (size_t i = 0; i < y.size(); ++i) y[i] += o.displacement[i];
  set_points(open, y);
  const double sd_open = max_signed_distance(y, lumen);
  const Orifice orifice = orifice_area(open, lumen, p.centre, p.axis, 2.5e-4);
  std::printf("%s: open max sd %.3f mm, orifice %.1f %% of %.1f mm^2\n", GetParam().c_str(), sd_open * 1e3,
              100 * orifice.fraction(), orifice.lumen_area * 1e6);
  EXPECT_LE(sd_open, 0.0);
  EXPECT_GE(orifice.fraction(), 0.6);
}

INSTANTIATE_TEST_SUITE_P(Patients, SyntheticPatient, ::testing::Values("patient-a", "patient-b"));

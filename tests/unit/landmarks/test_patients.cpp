// pulmo-landmarks on synthetic patients made at test time (pulmo-synth artery, capped by
// pulmo-surface; both from the build's bin folder, PULMO_BIN), against truth.json's valve block:
// ring centre distance [mm], axis angle [deg] and, where there are sinuses, the commissure
// azimuth error [deg]. The pass marks: 1 mm, 3 degrees, 5 degrees.
#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <vtkPolyData.h>

#include "pipeline/units.hpp"
#include "pipeline/vtk_io.hpp"
#include "preprocess/landmarks/landmarks.hpp"

using namespace pulmo;
using namespace pulmo::landmarks;

namespace {

std::string bin(const std::string& stage) {
  const char* b = std::getenv("PULMO_BIN");
  return std::string(b ? b : PULMO_BINARY_DIR "/bin") + "/" + stage;
}
Vec3 vec(const nlohmann::json& j) { return Vec3(j[0].get<double>(), j[1].get<double>(), j[2].get<double>()); }

struct Errors {
  double centre_mm, axis_deg, commissure_deg;
};

Errors errors_against(const Result& r, const nlohmann::json& truth) {
  const auto& v = truth["valve"];
  const Vec3 c = vec(v["centre"]) * 1e-3, axis = vec(v["axis"]).normalized(), ref = vec(v["angle_reference"]);
  const Vec3 e1 = (ref - ref.dot(axis) * axis).normalized(), e2 = axis.cross(e1);
  Errors e{};
  e.centre_mm = (r.ring_point - c).norm() * 1e3;
  e.axis_deg = std::acos(std::clamp(r.ring_normal.dot(axis), -1.0, 1.0)) * 180 / M_PI;
  for (const auto& p : r.commissures) {
    const Vec3 d = p - c;
    const double az = std::atan2(d.dot(e2), d.dot(e1)) * 180 / M_PI;
    double best = 360;
    for (const auto& t : v["commissure_angles_deg"]) best = std::min(best, std::abs(std::remainder(az - t.get<double>(), 360.0)));
    e.commissure_deg = std::max(e.commissure_deg, best);
  }
  return e;
}

// Makes the patient (pulmo-synth artery ARGS), caps it (pulmo-surface, default remeshing) and
// returns its folder; empty when the stages are not built.
std::string make_patient(const std::string& name, const std::string& synth_args) {
  if (!std::filesystem::exists(bin("pulmo-synth")) || !std::filesystem::exists(bin("pulmo-surface"))) return "";
  const std::string dir = ::testing::TempDir() + "landmarks-" + name;
  std::filesystem::remove_all(dir);
  const std::string synth = bin("pulmo-synth") + " artery -q " + synth_args + " -o " + dir;
  EXPECT_EQ(std::system(synth.c_str()), 0) << synth;
  const std::string surface = bin("pulmo-surface") + " -q -i " + dir + "/artery-open.stl --length-unit mm -o " + dir +
                              "/capped.vtp";
  EXPECT_EQ(std::system(surface.c_str()), 0) << surface;
  return dir;
}

void check_patient(const std::string& name, const std::string& synth_args, bool sinuses) {
  const std::string dir = make_patient(name, synth_args);
  if (dir.empty()) {
    GTEST_SKIP() << "pulmo-synth and pulmo-surface are not built (PULMO_AREAS)";
  }
  auto capped = read_surface(dir + "/capped.vtp");
  scale_to_metres(capped, metres_per(resolve_length_unit("", capped, "capped"), "capped"));
  const Result r = find_landmarks(capped, Options{}, dir + "/capped.vtp");
  const auto truth = nlohmann::json::parse(std::ifstream(dir + "/truth.json"));
  const Errors e = errors_against(r, truth);
  std::printf("%s: sinuses %s (lobe ratio %.3f), ring centre %.3f mm, axis %.3f deg, commissures %.2f deg\n",
              name.c_str(), r.sinus.detected ? "found" : "none", r.sinus.peak_lobe_ratio, e.centre_mm, e.axis_deg,
              e.commissure_deg);
  EXPECT_EQ(r.sinus.detected, sinuses);
  EXPECT_LT(e.centre_mm, 1.0);
  EXPECT_LT(e.axis_deg, 3.0);
  if (sinuses) {
    EXPECT_LT(e.commissure_deg, 5.0);
  }
  // Every landmark on the wall: stent vertices in the ring plane, commissures below it.
  for (const auto& p : r.stent_vertices) EXPECT_NEAR((p - r.ring_point).dot(r.ring_normal), 0, 1e-9);
  for (const auto& p : r.commissures) EXPECT_NEAR((p - r.ring_point).dot(r.ring_normal), -3e-3, 1e-9);
}

const std::string tiny = std::string("--prm ") + PULMO_SOURCE_DIR + "/tests/e2e/tiny/synth.prm";

}  // namespace

TEST(Patients, patient_a) { check_patient("patient_a", "--preset patient-a " + tiny, true); }

TEST(Patients, patient_b) {
  check_patient("patient_b", "--preset patient-b --set mesh/grid_spacing=0.75 --set mesh/target_triangles=6000", true);
}

TEST(Patients, no_sinuses) {
  // patient-a's RVOT (12 mm, the length landmarks/ring_distance = 1.15 inlet diameters stands for),
  // coarse like the tiny patient.
  check_patient("no_sinuses",
                "--preset patient-a --set mesh/grid_spacing=0.8 --set mesh/target_triangles=6000 --set artery/sinus_bulge=0",
                false);
}

// Placement errors against landmark noise from 0 to 1 mm on pulmo-synth's two patients
//: the exact landmarks of truth.json perturbed here with fixed seeds by the same
// model as pulmo-synth (each point by a random vector of RMS length `noise`, the ring
// normal tilted by noise / ring radius). Prints a Markdown table, for the fine wall (the
// test's fan capper on pulmo-synth's surface) and for the coarse demo-resolution wall that
// `make patient RES=demo` gives (tests/unit/valve-place/data/patient-*-demo-surface.vtp),
// with the triangles the resizing folded before the repair and left in the valve.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <string>
#include <utility>

#include <gtest/gtest.h>
#include <vtkPolyData.h>

#include "pipeline/errors.hpp"
#include "pipeline/vtk_io.hpp"
#include "preprocess/valve-place/placement.hpp"
#include "../../unit/valve-place/synthetic_valve.hpp"

using namespace pulmo::valve;
using namespace pulmo::valve::synthetic;

namespace {
Vec3 vec(const nlohmann::json& j) { return Vec3(j[0].get<double>(), j[1].get<double>(), j[2].get<double>()); }
nlohmann::json arr(const Vec3& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); }

nlohmann::json perturb(nlohmann::json lm, double noise_mm, double ring_radius_mm, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0, 1);
  auto jitter = [&](nlohmann::json& p) { p = arr(vec(p) + Vec3(n(rng), n(rng), n(rng)) * noise_mm / std::sqrt(3.0)); };
  for (auto& p : lm["stent_vertices"]) jitter(p);
  for (auto& p : lm["commissures"]) jitter(p);
  jitter(lm["ring_plane"]["point"]);
  const Vec3 normal = vec(lm["ring_plane"]["normal"]).normalized();
  Vec3 e1, e2;
  plane_basis(normal, e1, e2);
  const double tilt = noise_mm / ring_radius_mm / std::sqrt(2.0);
  lm["ring_plane"]["normal"] = arr((normal + tilt * (n(rng) * e1 + n(rng) * e2)).normalized());
  return lm;
}
}  // namespace

TEST(ValvePlacement, ErrorsAgainstLandmarkNoise) {
  const std::string tpl_path = std::string(PULMO_SOURCE_DIR) + "/data/valve/template.vtp";
  if (!std::ifstream(tpl_path)) GTEST_SKIP() << "no pulmo-synth data";
  const auto tpl = read_template(tpl_path, "", true);
  std::printf("\n| patient | wall | noise [mm] | centre [mm] mean / max | axis [deg] mean / max | commissures [deg] "
              "mean / max | attachment-wall [mm] max | folded triangles (before repair) max |\n"
              "|---|---|---|---|---|---|---|---|\n");
  const std::pair<std::string, std::string> cases[] = {
      {"fine", "patient-a"}, {"fine", "patient-b"}, {"demo", "patient-a"}, {"demo", "patient-b"}};
  nlohmann::json folding_landmarks;  // one noisy case whose resizing folded (for the refusal check)
  std::string folding_patient;
  for (const auto& [wall, patient] : cases) {
    const std::string dir = std::string(PULMO_SOURCE_DIR) + "/data/cases/" + patient;
    const auto truth = read_json(dir + "/truth.json");
    auto capped = wall == "fine" ? cap_synthetic_artery(dir + "/artery-open.vtp", truth)
                                 : pulmo::read_surface(std::string(PULMO_SOURCE_DIR) + "/tests/unit/valve-place/data/" +
                                                       patient + "-demo-surface.vtp");
    const Lumen lumen(capped, "capped");
    const auto& v = truth["valve"];
    const Vec3 centre = vec(v["centre"]) * 1e-3, axis = vec(v["axis"]).normalized(), ref = vec(v["angle_reference"]);
    const Vec3 e1 = (ref - ref.dot(axis) * axis).normalized(), e2 = axis.cross(e1);
    for (double noise : {0.0, 0.25, 0.5, 0.75, 1.0}) {
      const int seeds = noise == 0 ? 1 : 6;
      double c_sum = 0, c_max = 0, a_sum = 0, a_max = 0, k_sum = 0, k_max = 0, att_max = 0;
      int folded_max = 0, folded_before_max = 0;
      for (int seed = 1; seed <= seeds; ++seed) {
        const auto lm = perturb(truth["landmarks_exact"], noise, v["ring_radius"].get<double>(), unsigned(seed));
        const std::string path = write_temp_text(lm.dump(), "noise.json");
        const Placement p = place_valve(tpl, lumen, read_landmarks(path, ""), {}, "capped", path);
        const double ce = (p.centre - centre).norm() * 1e3, ae = angle_between(p.axis, axis) * 180 / M_PI;
        double ke = 0;
        for (const auto& c : p.commissures) {
          const Vec3 d = c - centre;
          const double az = std::atan2(d.dot(e2), d.dot(e1)) * 180 / M_PI;
          double best = 1e9;
          for (const auto& t : v["commissure_angles_deg"])
            best = std::min(best, std::abs(std::remainder(az - t.get<double>(), 360.0)));
          ke = std::max(ke, best);
        }
        c_sum += ce, a_sum += ae, k_sum += ke;
        c_max = std::max(c_max, ce), a_max = std::max(a_max, ae), k_max = std::max(k_max, ke);
        att_max = std::max(att_max, p.max_attachment_wall_distance * 1e3);
        folded_max = std::max(folded_max, p.folded_triangles);
        folded_before_max = std::max(folded_before_max, p.folded_before_repair);
        if (p.folded_before_repair > 0 && wall == "fine" && folding_patient.empty()) {
          folding_landmarks = lm;
          folding_patient = patient;
        }
      }
      std::printf("| %s | %s | %.2f | %.3f / %.3f | %.3f / %.3f | %.3f / %.3f | %.3f | %d (%d) |\n", patient.c_str(),
                  wall.c_str(), noise, c_sum / seeds, c_max, a_sum / seeds, a_max, k_sum / seeds, k_max, att_max,
                  folded_max, folded_before_max);
      // The written valve is never folded (what is left is repaired, or the stage refuses).
      EXPECT_EQ(folded_max, 0);
      // The resizing itself folds nothing on the demo walls (where patient-b's valve folded 3
      // triangles before commit 0e836e3, 2026-12-13) nor on the fine walls up to 0.25 mm of noise; beyond
      // that a few slivers next to a commissure can still fold and the repair unfolds them
      // (the closest-point resizing folded 1-9 triangles in 38 of these 50 fine-wall runs).
      if (wall == "demo" || noise <= 0.25) {
        EXPECT_EQ(folded_before_max, 0);
      }
      if (noise == 0) {
        EXPECT_LT(c_max, 0.5);
        EXPECT_LT(a_max, 2.0);
        EXPECT_LT(k_max, 2.0);
      }
      EXPECT_LT(att_max, 0.3);
    }
  }
  // Without the repair (resize/unfold_rounds = 0) such a fold is refused, naming the triangles.
  if (!folding_patient.empty()) {
    const std::string dir = std::string(PULMO_SOURCE_DIR) + "/data/cases/" + folding_patient;
    const Lumen lumen(cap_synthetic_artery(dir + "/artery-open.vtp", read_json(dir + "/truth.json")), "capped");
    const std::string path = write_temp_text(folding_landmarks.dump(), "folding.json");
    PlaceOptions no_repair;
    no_repair.unfold_rounds = 0;
    try {
      place_valve(tpl, lumen, read_landmarks(path, ""), no_repair, "capped", path);
      ADD_FAILURE() << "a folded resizing was accepted with resize/unfold_rounds = 0";
    } catch (const pulmo::NumericalError& e) {
      std::printf("refused without repair: %s\n", e.what());
      EXPECT_NE(std::string(e.what()).find("(triangle "), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("resize/unfold_rounds = 0"), std::string::npos) << e.what();
    }
  }
}

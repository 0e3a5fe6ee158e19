// pulmo-landmarks from the shell: a full run writes landmarks.json (the schema pulmo-valve-place
// reads, in mm, plus method, sinus detection and diameter profile), its .used.prm and
// .provenance.json and the PNG; each refusal of the issue is one sentence and exit 1, with
// nothing written.
#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <vtkPolyData.h>

#include "tubes.hpp"

using namespace pulmo::landmarks::test;

namespace {

std::string bin(const std::string& stage) {
  const char* b = std::getenv("PULMO_BIN");
  return std::string(b ? b : PULMO_BINARY_DIR "/bin") + "/" + stage;
}

struct StageRun {
  int code;
  std::string err;
};

StageRun run(const std::string& args) {
  const std::string err_file = ::testing::TempDir() + "landmarks-stage.err";
  const int status = std::system((bin("pulmo-landmarks") + " " + args + " -q 2> " + err_file).c_str());
  std::stringstream s;
  s << std::ifstream(err_file).rdbuf();
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, s.str()};
}

bool exists(const std::string& p) { return std::filesystem::exists(p); }

std::string fresh_dir(const std::string& name) {
  const std::string d = ::testing::TempDir() + name;
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

void expect_refusal(const std::string& surface, const std::string& words) {
  const std::string dir = fresh_dir("landmarks-refusal");
  const StageRun r = run("-i " + surface + " -o " + dir + "/landmarks.json");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "one line expected:\n" << r.err;
  EXPECT_EQ(r.err.rfind("pulmo-landmarks: error: ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find(words), std::string::npos) << r.err;
  EXPECT_FALSE(exists(dir + "/landmarks.json"));
  EXPECT_FALSE(exists(dir + "/landmarks.png"));
  std::printf("refused: %s", r.err.c_str());
}

}  // namespace

TEST(Stage, WritesLandmarksSidecarsAndImage) {
  TubeSpec spec;
  spec.pieces = {{0.08}};
  spec.radius = [](double s, double th) {
    const double u = (s - 0.025) / 0.008, g = std::max(0.0, 1 - u * u);
    return 0.012 + 0.003 * g * 0.5 * (1 + std::cos(3 * th));
  };
  spec.around = 96;
  spec.spacing = 0.5e-3;
  const std::string in = write_temp(make_tube(spec).surface, "landmarks-stage-sinus.vtp");
  const std::string dir = fresh_dir("landmarks-stage");
  const StageRun r = run("-i " + in + " -o " + dir + "/landmarks.json --profile " + dir + "/profile.csv");
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* f : {"landmarks.json", "landmarks.json.used.prm", "landmarks.json.provenance.json", "profile.csv"})
    EXPECT_TRUE(exists(dir + "/" + f)) << f;
  const char* display = std::getenv("DISPLAY");
  const bool can_draw = (display && *display) || std::system("command -v xvfb-run > /dev/null 2>&1") == 0;
  if (can_draw) {
    EXPECT_TRUE(exists(dir + "/landmarks.png")) << r.err;
  } else {
    EXPECT_NE(r.err.find("warning: no image"), std::string::npos) << r.err;
  }
  const auto j = nlohmann::json::parse(std::ifstream(dir + "/landmarks.json"));
  EXPECT_EQ(j["unit"], "mm");
  EXPECT_EQ(j["method"], "pulmo-landmarks");
  ASSERT_EQ(j["stent_vertices"].size(), 6u);
  ASSERT_EQ(j["commissures"].size(), 3u);
  for (const auto& p : j["stent_vertices"]) EXPECT_EQ(p.size(), 3u);
  EXPECT_EQ(j["ring_plane"]["point"].size(), 3u);
  EXPECT_EQ(j["ring_plane"]["normal"].size(), 3u);
  EXPECT_TRUE(j["sinus"]["detected"].get<bool>());
  EXPECT_GT(j["diameter_profile"]["s_mm"].size(), 10u);
  // Millimetres: the ring plane sits 2 mm past the junction, about 34.6 mm up the tube.
  EXPECT_NEAR(j["ring_plane"]["point"][2].get<double>(), 25 + 8 * std::sqrt(0.9) + 2, 0.5);
  EXPECT_NEAR(j["ring_plane"]["normal"][2].get<double>(), 1.0, 1e-4);
  const double rx = j["stent_vertices"][0][0].get<double>(), ry = j["stent_vertices"][0][1].get<double>();
  EXPECT_NEAR(std::hypot(rx, ry), 12, 0.1);
}

TEST(Stage, RefusesASurfaceWithoutAnInlet) {
  TubeSpec spec;
  spec.pieces = {{0.06}};
  spec.radius = [](double, double) { return 0.012; };
  spec.inlet_tag = 3;
  spec.outlet_tag = 4;
  expect_refusal(write_temp(make_tube(spec).surface, "landmarks-no-inlet.vtp"), "no inlet");
}

TEST(Stage, RefusesATooShortVessel) {
  TubeSpec spec;
  spec.pieces = {{0.02}};
  spec.radius = [](double, double) { return 0.013; };
  expect_refusal(write_temp(make_tube(spec).surface, "landmarks-short.vtp"), "outside the vessel");
}

TEST(Stage, RefusesARingPlaneThatCutsTwoLoops) {
  TubeSpec spec;
  spec.pieces = {{0.04}, {M_PI * 0.013, M_PI}, {0.035}};
  spec.radius = [](double, double) { return 0.010; };
  expect_refusal(write_temp(make_tube(spec).surface, "landmarks-hairpin.vtp"), "cuts the wall in 2 loops");
}

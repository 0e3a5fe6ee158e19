// pulmo-fsi on several ranks and across restarts:
//  - a short run (pulsatile inlet pressure) at a tight linear tolerance (1e-10) on 1, 2
//    and 3 ranks agrees to 1e-6 relative per field;
//  - restart: a run stopped at step 10 and continued with --restart reproduces the
//    uninterrupted run's fields to 1e-8 relative on the same rank count, and to 1e-6 on
//    another rank count.
//  - the same with the valve: Full FSI (the implicit valve-velocity coupling, its band
//    integrals summed over ranks, the extra solve x1, both at 1e-10) through an opening:
//    c(t) agrees to 1e-6 on 1, 2 and 3 ranks; a restart from a checkpoint in the middle of
//    the opening continues c(t) to 1e-8 on the same ranks and to 1e-6 on another count,
//    and keeps the events of the steps before it.
//  - an RCR outlet (its low-rank implicit term over ranks, its capacitor in the
//    checkpoint): 1, 2 and 3 ranks agree to 1e-6; a restart continues to 1e-8 on the same
//    ranks and 1e-6 on another count, the capacitor pressure included.
// Fields are compared in mesh input order from the checkpoints (checkpoint/state.h5).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "pipeline/table.hpp"
#include "pipeline/valve/valve_geometry.hpp"
#include "pipeline/xdmf.hpp"
#include "support/disc_valve.hpp"
#include "support/exe.hpp"
#include "support/pipe_mesh.hpp"
#include "support/run_case.hpp"

using namespace pulmo::fsi;
using namespace pulmo::fsi::testing;

namespace {

const char* prm_text = R"(subsection physics
  set density = 1060
  set viscosity = 3.5e-3
end
subsection time
  set time step = 1e-3
  set end time = END
end
subsection valve
  set motion = none
end
subsection boundary conditions
  set wall = wall
  set pressure = inlet: 50*sin(pi*t/0.04); outlet: 0
end
subsection linear solver
  set relative tolerance = 1e-10
end
subsection output
  set every = 10
  set checkpoint every = 10
  set progress = false
end
)";

std::string folder() {
  static const std::string d = scratch_folder("mpi");
  return d;
}

// `outlet`: an extra line of 'boundary conditions' (an RCR outlet), or empty.
std::string prm(double end, const std::string& outlet = "") {
  std::string s = prm_text;
  s.replace(s.find("END"), 3, std::to_string(end));
  if (!outlet.empty()) s.replace(s.find("  set pressure = inlet"), 0, "  " + outlet + "\n");
  const std::string path = folder() + "/fsi-" + std::to_string(static_cast<int>(std::lround(end * 1000))) +
                           (outlet.empty() ? "" : "-rcr") + ".prm";
  write_file(path, s);
  return path;
}

// The RCR outlet of the outlet tests: Rd C = 0.1 s, so its capacitor charges over the run.
const std::string rcr_outlet = "set rcr = outlet: 1e5, 1e-7, 1e6";

std::string mesh() {
  const std::string path = folder() + "/pipe.vtu";
  if (!std::filesystem::exists(path)) {
    PipeSpec s;
    s.core = 4;
    s.ring = 2;
    s.layers = 12;
    write_vtu(make_pipe(s), path);
  }
  return path;
}

void run_fsi(int ranks, const std::string& out, double end, const std::string& extra = "",
             const std::string& outlet = "") {
  const std::string cmd = std::string(PULMO_MPIRUN) + " --oversubscribe -np " + std::to_string(ranks) + " " +
                          pulmo_fsi() + " --mesh " + mesh() + " --prm " + prm(end, outlet) + " -o " + out + " -q " +
                          extra;
  const auto r = run_command(cmd, out + ".log");
  ASSERT_EQ(r.code, 0) << cmd << "\n" << r.output;
}

// The valve case: a three-leaflet flat valve across the pipe, opened by the inlet pressure.
const char* valve_prm_text = R"(subsection physics
  set density = 1060
  set viscosity = 3.5e-3
end
subsection time
  set time step = 1e-3
  set end time = END
end
subsection valve
  set motion = full-fsi
  set coupling = implicit
  set velocity fraction = 0.3
  set density factor = 0.05
  set valve damping = 0
  set elasticity = 0
  set resistance = 1e3
  set half thickness = 2e-3
  set velocity solve tolerance = 1e-10
end
subsection boundary conditions
  set wall = wall
  set pressure = inlet: 40; outlet: 0
end
subsection linear solver
  set relative tolerance = 1e-10
end
subsection output
  set every = 10
  set checkpoint every = 10
  set progress = false
end
)";

std::string valve_prm(double end) {
  std::string s = valve_prm_text;
  s.replace(s.find("END"), 3, std::to_string(end));
  const std::string path = folder() + "/fsi-valve-" + std::to_string(static_cast<int>(std::lround(end * 1000))) + ".prm";
  write_file(path, s);
  return path;
}

std::string valve_file() {
  const std::string path = folder() + "/valve.vtp";
  if (!std::filesystem::exists(path))
    pulmo::valve_geometry::write_valve_surface(three_sector_disc_valve(0.0095, 0.02, 8, 10), 0.0, path);
  return path;
}

void run_valve(int ranks, const std::string& out, double end, const std::string& extra = "") {
  const std::string cmd = std::string(PULMO_MPIRUN) + " --oversubscribe -np " + std::to_string(ranks) + " " +
                          pulmo_fsi() + " --mesh " + mesh() + " --valve " + valve_file() + " --prm " + valve_prm(end) +
                          " -o " + out + " -q " + extra;
  const auto r = run_command(cmd, out + ".log");
  ASSERT_EQ(r.code, 0) << cmd << "\n" << r.output;
}

std::vector<double> column(const std::string& run, const std::string& name) {
  return pulmo::read_csv(run + "/monitor.csv", true).column(name);
}

// Largest |a - b| over the rows both have (b's first `offset` rows skipped).
double largest_difference(const std::vector<double>& a, const std::vector<double>& b) {
  EXPECT_EQ(a.size(), b.size());
  double d = 0;
  for (size_t i = 0; i < std::min(a.size(), b.size()); ++i) d = std::max(d, std::abs(a[i] - b[i]));
  return d;
}

double relative_difference(const std::string& a, const std::string& b, const std::string& field) {
  const auto x = pulmo::h5_read_doubles(a + "/checkpoint/state.h5", field);
  const auto y = pulmo::h5_read_doubles(b + "/checkpoint/state.h5", field);
  EXPECT_EQ(x.size(), y.size());
  double diff = 0, scale = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    diff = std::max(diff, std::abs(x[i] - y[i]));
    scale = std::max(scale, std::abs(y[i]));
  }
  return diff / std::max(scale, 1e-300);
}

}  // namespace

TEST(FsiMpi, OneTwoThreeRanksAgree) {
  const std::string base = folder() + "/np1";
  run_fsi(1, base, 0.02);
  for (int np : {2, 3}) {
    const std::string out = folder() + "/np" + std::to_string(np);
    run_fsi(np, out, 0.02);
    for (const char* f : {"/velocity", "/pressure"}) {
      const double d = relative_difference(out, base, f);
      std::printf("%d ranks vs 1: %s differs by %.3g (relative)\n", np, f, d);
      EXPECT_LT(d, 1e-6) << f;
    }
  }
}

TEST(FsiMpi, RestartReproducesTheUninterruptedRun) {
  const std::string full = folder() + "/full";
  run_fsi(1, full, 0.02);
  const std::string first = folder() + "/first";
  run_fsi(1, first, 0.01);
  const std::string second = folder() + "/second";
  run_fsi(1, second, 0.02, "--restart " + first);
  const std::string other = folder() + "/second-np2";
  run_fsi(2, other, 0.02, "--restart " + first);
  for (const char* f : {"/velocity", "/pressure"}) {
    const double same = relative_difference(second, full, f), across = relative_difference(other, full, f);
    std::printf("restart %s: same ranks %.3g, 2 ranks %.3g (relative)\n", f, same, across);
    EXPECT_LT(same, 1e-8) << f;
    EXPECT_LT(across, 1e-6) << f;
  }
}

TEST(FsiMpi, FullFsiOpeningAgreesOnOneTwoThreeRanks) {
  const std::string base = folder() + "/valve-np1";
  run_valve(1, base, 0.02);
  const auto c1 = column(base, "c");
  int moving = 0;
  for (double c : c1) moving += c > 0 && c < 1;
  std::printf("valve: c from %.4g to %.4g over %zu steps, %d of them opening\n", c1.front(), c1.back(), c1.size(),
              moving);
  EXPECT_GE(moving, 5) << "the valve does not move through an opening in this run";
  for (int np : {2, 3}) {
    const std::string out = folder() + "/valve-np" + std::to_string(np);
    run_valve(np, out, 0.02);
    const double d = largest_difference(column(out, "c"), c1);
    std::printf("valve: %d ranks vs 1: c(t) differs by %.3g\n", np, d);
    EXPECT_LT(d, 1e-6);
  }
}

TEST(FsiMpi, FullFsiRestartInTheMiddleOfTheOpening) {
  const std::string full = folder() + "/valve-full";
  run_valve(1, full, 0.02);
  const std::string first = folder() + "/valve-first";
  run_valve(1, first, 0.01);
  const double c_mid = column(first, "c").back();
  std::printf("valve: restart at c = %.4g\n", c_mid);
  EXPECT_GT(c_mid, 0.0);
  EXPECT_LT(c_mid, 1.0);
  const std::string second = folder() + "/valve-second";
  run_valve(1, second, 0.02, "--restart " + first);
  const std::string other = folder() + "/valve-second-np2";
  run_valve(2, other, 0.02, "--restart " + first);
  // The continuation's monitor.csv holds the whole run (the steps before the checkpoint
  // copied from the first part), so it is compared row for row with the uninterrupted one.
  const auto reference = column(full, "c");
  const double same = largest_difference(column(second, "c"), reference);
  const double across = largest_difference(column(other, "c"), reference);
  std::printf("valve restart: c(t) same ranks %.3g, 2 ranks %.3g\n", same, across);
  EXPECT_LT(same, 1e-8);
  EXPECT_LT(across, 1e-6);
  const auto events = [](const std::string& run) {
    std::ifstream in(run + "/summary.json");
    return nlohmann::json::parse(in)["valve_events"];
  };
  const auto full_events = events(full), restarted = events(second);
  ASSERT_EQ(full_events.size(), restarted.size());
  ASSERT_GT(full_events.size(), 0u);
  EXPECT_NEAR(full_events[0]["start"].get<double>(), restarted[0]["start"].get<double>(), 1e-12);
}

TEST(FsiMpi, RcrOutletAgreesOverRanksAndRestarts) {
  const std::string base = folder() + "/rcr-np1";
  run_fsi(1, base, 0.02, "", rcr_outlet);
  const auto pc = column(base, "pC_outlet");
  std::printf("rcr: capacitor pressure %.4g Pa at the end\n", pc.back());
  EXPECT_GT(std::abs(pc.back()), 1e-3);
  for (int np : {2, 3}) {
    const std::string out = folder() + "/rcr-np" + std::to_string(np);
    run_fsi(np, out, 0.02, "", rcr_outlet);
    const double d = relative_difference(out, base, "/velocity");
    const double dp = largest_difference(column(out, "pC_outlet"), pc) / std::abs(pc.back());
    std::printf("rcr: %d ranks vs 1: velocity %.3g, capacitor %.3g (relative)\n", np, d, dp);
    EXPECT_LT(d, 1e-6);
    EXPECT_LT(dp, 1e-6);
  }
  const std::string first = folder() + "/rcr-first";
  run_fsi(1, first, 0.01, "", rcr_outlet);
  const std::string second = folder() + "/rcr-second", other = folder() + "/rcr-second-np2";
  run_fsi(1, second, 0.02, "--restart " + first, rcr_outlet);
  run_fsi(2, other, 0.02, "--restart " + first, rcr_outlet);
  const double same = relative_difference(second, base, "/velocity"), across = relative_difference(other, base, "/velocity");
  const double pc_same = largest_difference(column(second, "pC_outlet"), pc) / std::abs(pc.back());
  const double pc_across = largest_difference(column(other, "pC_outlet"), pc) / std::abs(pc.back());
  std::printf("rcr restart: velocity same ranks %.3g, 2 ranks %.3g; capacitor %.3g, %.3g (relative)\n", same, across,
              pc_same, pc_across);
  EXPECT_LT(same, 1e-8);
  EXPECT_LT(across, 1e-6);
  EXPECT_LT(pc_same, 1e-8);
  EXPECT_LT(pc_across, 1e-6);
}

// pulmo-fsi on several ranks and across restarts:
//  - a short run (pulsatile inlet pressure) at a tight linear tolerance (1e-10) on 1, 2
//    and 3 ranks agrees to 1e-6 relative per field;
//  - restart: a run stopped at step 10 and continued with --restart reproduces the
//    uninterrupted run's fields to 1e-8 relative on the same rank count, and to 1e-6 on
//    another rank count.
// Fields are compared in mesh input order from the checkpoints (checkpoint/state.h5).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "pipeline/xdmf.hpp"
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

std::string prm(double end) {
  std::string s = prm_text;
  s.replace(s.find("END"), 3, std::to_string(end));
  const std::string path = folder() + "/fsi-" + std::to_string(static_cast<int>(std::lround(end * 1000))) + ".prm";
  write_file(path, s);
  return path;
}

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

void run_fsi(int ranks, const std::string& out, double end, const std::string& extra = "") {
  const std::string cmd = std::string(PULMO_MPIRUN) + " --oversubscribe -np " + std::to_string(ranks) + " " +
                          pulmo_fsi() + " --mesh " + mesh() + " --prm " + prm(end) + " -o " + out + " -q " + extra;
  const auto r = run_command(cmd, out + ".log");
  ASSERT_EQ(r.code, 0) << cmd << "\n" << r.output;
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

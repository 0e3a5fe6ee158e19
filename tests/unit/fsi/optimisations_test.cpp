// pulmo-fsi's speed-ups leave the results unchanged to solver tolerance: a short
// pulsatile run through a valve opening (a flat resistive disc swinging downstream, so the
// band moves) with every optimisation off (preconditioner rebuilt every step, BoomerAMG at
// hypre's defaults, MatSetValuesBlockedLocal for every cell, exact distance at every point of
// the valve's box, GMRES started from the last solution) and on (the defaults), at a tight
// linear tolerance (1e-12 on the true residual, GMRES preconditioned from the right: with the
// default left preconditioning the tolerance bounds the preconditioned residual, so two
// preconditioners would leave solutions that differ by about cond x tolerance). max |on - off|
// over the velocity components / max |u|, and the same for p, must stay below 1e-6 (the bound
// the MPI-equivalence test sets for runs on other rank counts, whose preconditioners differ too); the "on" run
// must really have reused its preconditioner. The optimised element kernel is checked against
// the reference one in kernels_test.cpp.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>

#include "support/disc_valve.hpp"
#include "support/pipe_mesh.hpp"
#include "support/run_case.hpp"

using namespace pulmo::fsi;
using namespace pulmo::fsi::testing;

namespace {

std::vector<std::string> settings(const std::string& table) {
  return {"time/time step=1e-3",
          "time/end time=0.012",
          "valve/motion=table",
          "valve/opening table=" + table,
          "valve/resistance=1e3",
          "valve/half thickness=2e-3",
          "boundary conditions/wall=wall",
          "boundary conditions/pressure=inlet: 50*sin(pi*t/0.02); outlet: 0",
          "linear solver/relative tolerance=1e-12",
          // Right preconditioning: GMRES then bounds the true residual, the same quantity for
          // both preconditioners (left, it bounds B r, and a weaker B loosens the solution).
          "linear solver/petsc options=-ksp_pc_side right",
          "output/every=1000",
          "output/checkpoint every=5"};
}

}  // namespace

TEST(FsiOptimisations, SameFieldsWithAndWithoutEverySpeedUp) {
  const auto mesh = make_pipe(valve_test_pipe());
  const std::string folder = scratch_folder("optimisations");
  const std::string table = folder + "/opening.csv";
  std::ofstream(table) << "t,c\n0,0\n0.004,0\n0.008,1\n1,1\n";

  auto off = settings(table);
  off.insert(off.end(), {"linear solver/preconditioner rebuild every=1", "linear solver/amg options=",
                         "linear solver/direct matrix insertion=false", "valve/band shortcuts=false",
                         "linear solver/extrapolated initial guess=false"});
  const auto slow = run_case(mesh, off, folder + "/off", flat_disc_valve());
  const auto fast = run_case(mesh, settings(table), folder + "/on", flat_disc_valve());

  const long steps = slow.summary["steps"].get<long>();
  ASSERT_EQ(steps, 12);
  EXPECT_EQ(slow.summary["preconditioner_builds"].get<long>(), steps);
  EXPECT_LT(fast.summary["preconditioner_builds"].get<long>(), steps);  // reuse happened
  ASSERT_EQ(slow.solution.size(), fast.solution.size());
  for (int field = 0; field < 2; ++field) {  // velocity (3 components), pressure
    double scale = 0, diff = 0;
    for (size_t i = 0; i < slow.solution.size(); ++i) {
      if ((i % 4 == 3) != (field == 1)) continue;
      scale = std::max(scale, std::abs(slow.solution[i]));
      diff = std::max(diff, std::abs(fast.solution[i] - slow.solution[i]));
    }
    ASSERT_GT(scale, 0.0) << "field " << field;
    std::printf("%s: max |on - off| / max |off| = %.3g\n", field ? "p" : "u", diff / scale);
    EXPECT_LT(diff / scale, 1e-6) << (field ? "p" : "u") << ": max |on - off| = " << diff << ", max |off| = " << scale;
  }
}

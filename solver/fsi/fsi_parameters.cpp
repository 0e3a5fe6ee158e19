#include "solver/fsi/fsi_parameters.hpp"

#include "solver/fsi/bc/boundary_conditions.hpp"
#include "solver/fsi/bc/circulation_link.hpp"
#include "solver/fsi/riis/valve_motion.hpp"
#include "solver/fsi/solve/linear_solver.hpp"

namespace pulmo::fsi {

void declare_fsi_parameters(Parameters& prm) {
  prm.real("physics/density", 1.06e3, "kg/m^3", "blood density rho (thesis 4.1)", 1.0, 1e5)
      .real("physics/viscosity", 3.5e-3, "Pa s", "blood dynamic viscosity mu (thesis 4.1)", 1e-8, 1e3)
      .selection("physics/viscous term", "symmetric", {"symmetric", "laplacian"},
                 "mu (grad u + grad u^T) : grad v as thesis 2.2, or mu grad u : grad v (whose natural condition "
                 "a fully developed outflow satisfies exactly)")
      .real("time/start time", 0.0, "s", "t0: the first step solves for t0 + dt (thesis 4.3 starts just before "
                                         "the valve opens)")
      .real("time/end time", 1e-3, "s", "time of the last step")
      .real("time/time step", 1e-4, "s", "dt (BDF1, thesis 4.1); with time/adaptive the first step", 1e-9, 10.0)
      .selection("time/scheme", "bdf1", {"bdf1", "bdf2"},
                 "BDF1 (thesis 2.4) or variable-step BDF2 with extrapolated convection (its first step BDF1)")
      .boolean("time/adaptive", false,
               "choose each step from a local error estimate (time/tolerance) and the valve and boundary-data limits; "
               "false: the fixed 'time/time step' (thesis)")
      .real("time/dt min", 2e-5, "s",
            "adaptive: the smallest step (a step at dt min is accepted whatever its error). Full FSI's implicit "
            "valve coupling goes unstable below about 1e-5 s on the demo patients (a light valve's added mass)",
            1e-9, 10.0)
      .real("time/dt max", 7e-4, "s",
            "adaptive: the largest step (the CFL limit at the peak velocity, 0.9 m/s through the valve's 1.1-1.3 mm "
            "cells of the thesis meshes, is about 1.3 ms; with BDF2 on patient-a, 1 ms left the systolic peaks 1 % "
            "from the fixed 0.1 ms run, 0.8 and 0.7 ms 0.3 and 0.1 %, and a beat's OSI 0.063, 0.021 and 0.014 from "
            "the fixed 0.5 ms beat's: tests/validation/report.md)",
            1e-9, 10.0)
      .real("time/courant number", 0.0, "",
            "adaptive: the largest Courant number max |u| dt / h of a step, from the last step's velocity at each "
            "node and the shortest edge there; 0: no such limit (presets/adaptive-full-fsi.prm sets 1: the open "
            "valve's jet, which the error estimate's root mean square does not see)",
            0.0)
      .real("time/tolerance", 2e-3, "",
            "adaptive: the velocity's local error per step (root mean square over the nodes), relative to the step's "
            "largest |u|",
            1e-8, 1.0)
      .real("time/absolute tolerance", 1e-4, "m/s", "adaptive: the velocity's local error per step, absolute part",
            0.0)
      .integer("time/steps per valve motion", 20,
               "adaptive: a full opening or closing (c from 0 to 1) takes at least this many steps (|dc| and c'' per "
               "step)",
               1)
      .real("time/valve event step", 1e-4, "s",
            "adaptive: the step in which the valve leaves a bound (an opening or closing starts) is at most this, "
            "so that the event is placed to this accuracy (Full FSI: a longer such step is recomputed; "
            "instantaneous: the step before each instant)",
            1e-9, 10.0)
      .real("time/boundary change per step", 0.05, "",
            "adaptive: the largest change of a boundary signal (bc.csv column or expression) over a step, relative to "
            "its range over the run",
            1e-6, 1.0)
      .real("stabilisation/C_r", 30.0, "", "C_r = 60 * 2^(r-2) of tau_M (30 for Q1, thesis 2.5.1)", 0.0)
      .real("stabilisation/tau time step", 0.0, "s",
            "the dt of tau_M's rho^2/dt^2 term; 0: the time step (thesis 2.5.1), with time/adaptive the step but "
            "at most the first step 'time/time step'. A fixed value makes the stabilised operator independent of dt (time-step "
            "studies, solver/fsi/README.md)", 0.0)
      .boolean("stabilisation/supg pspg", true, "SUPG-PSPG VMS stabilisation (Q1-Q1 needs it)")
      .boolean("stabilisation/resistive term in tau_M", true,
               "include (R/eps)^2 delta^2 in tau_M as thesis 2.5.1 states")
      .integer("output/every", 100, "write fields and valve surfaces every K steps (and the last step)", 1)
      .real("output/interval", 0.0, "s",
            "write fields and valve surfaces at t0 + k * interval instead of every K steps (adaptive steps land "
            "on these times); 0: every K steps",
            0.0)
      .integer("output/checkpoint every", 500, "write a checkpoint every M steps (and the last step)", 1)
      .boolean("output/level set", true, "write phi and delta with the fields")
      .real("output/max velocity", 50.0, "m/s",
            "stop (exit 3) when |u| exceeds this bound anywhere: no physiological flow comes close", 0.0)
      .boolean("output/progress", true, "print a progress line with ETA");
  bc::declare_parameters(prm);
  bc::declare_circulation_parameters(prm);
  riis::declare_parameters(prm);
  prm.real("valve/density factor", 1.0, "", "full-fsi: s in rho_Gamma = s 2 eps rho")
      .text("valve/initial curvature term", "auto",
            "full-fsi: H0 in int (H - H_hat - H0) delta [1/m], or auto: the valve's bound (the smallest mean of "
            "H - H_hat over c on its surface, 20 intervals, as fsi-valve-shape) less valve/initial curvature margin")
      .real("valve/initial curvature margin", 20.0, "1/m",
            "full-fsi, initial curvature term = auto: H0 = the valve's bound less this (the calibration's margin)", 0.0)
      .selection("valve/fluid stress", "full", {"full", "pressure"},
                 "full-fsi: fluid force from the full normal stress jump or the pressure jump only");
  solve::declare_parameters(prm);
}

kernels::FluidCoefficients fluid_coefficients(const Parameters& prm) {
  kernels::FluidCoefficients k;
  k.density = prm.get_real("physics/density");
  k.viscosity = prm.get_real("physics/viscosity");
  k.dt = prm.get_real("time/time step");  // the step's own dt is set by the time loop
  k.tau_dt = prm.get_real("stabilisation/tau time step");
  // Adaptive steps keep tau_M's time scale at most the first step: with rho/dt following
  // longer steps the stabilised operator itself would change from step to step (by 30 % in
  // the flow of unit.fsi.time_stepping's pipe between dt = 0.5 ms and 0.07 ms) and the error
  // estimate would read that change as a time error; shorter steps than the first take
  // their own dt, since a tau_M much longer than the step destabilises the step (patient-a
  // at thesis resolution diverged at 2e-5 s steps after the valve's closure with tau_M's
  // time scale held at 1e-4 s).
  if (k.tau_dt == 0 && prm.get_bool("time/adaptive")) k.tau_dt_max = k.dt;
  k.c_r = prm.get_real("stabilisation/C_r");
  k.symmetric_viscous = prm.get_text("physics/viscous term") == "symmetric";
  k.supg_pspg = prm.get_bool("stabilisation/supg pspg");
  k.resistive_tau = prm.get_bool("stabilisation/resistive term in tau_M");
  return k;
}

}  // namespace pulmo::fsi

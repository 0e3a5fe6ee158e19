# The reduced valve ODE of pulmo-fsi and its event detection: no PETSc, no MPI inside,
# unit-tested on its own (tests/unit/fsi-valve). The valve's geometry (level set, delta,
# curvature) is pipeline/valve, shared with pulmo-post.
pulmo_add_library(NAME pulmo_fsi_valve
  SOURCES valve_dynamics.cpp
  LIBS pulmo_pipeline pulmo_valve_geometry Eigen3::Eigen ${VTK_LIBRARIES})

# The calibration proxy's helper: the ODE coefficients of a valve as functions of
# c (calibrate/README.md). A tool, not a pipeline stage.
add_executable(fsi-valve-shape calibrate/valve_shape.cpp)
target_link_libraries(fsi-valve-shape PRIVATE pulmo_fsi_valve)
pulmo_set_warnings(fsi-valve-shape)

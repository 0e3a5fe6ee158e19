# Valve geometry (narrow-band level set, delta, normal, curvature) and the reduced valve
# ODE of pulmo-fsi: no PETSc, no MPI inside, unit-tested on its own (tests/unit/fsi-valve).
pulmo_add_library(NAME pulmo_fsi_valve
  SOURCES triangle_bvh.cpp surface_curvature.cpp valve_level_set.cpp valve_surface_io.cpp
          valve_dynamics.cpp valve_events.cpp
  LIBS pulmo_pipeline Eigen3::Eigen ${VTK_LIBRARIES})

# The calibration proxy's helper (issue 8): the ODE coefficients of a valve as functions of
# c (calibrate/README.md). A tool, not a pipeline stage.
add_executable(fsi-valve-shape calibrate/valve_shape.cpp)
target_link_libraries(fsi-valve-shape PRIVATE pulmo_fsi_valve)
pulmo_set_warnings(fsi-valve-shape)

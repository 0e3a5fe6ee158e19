# pulmo-fsi unit tests. support/ holds the structured pipe meshes and the in-process
# runner that the mpi, validation and bench folders of fsi reuse.
add_library(pulmo_fsi_testsupport STATIC support/pipe_mesh.cpp support/run_case.cpp support/stage_pipe.cpp
            support/disc_valve.cpp)
target_include_directories(pulmo_fsi_testsupport PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pulmo_fsi_testsupport PUBLIC pulmo_fsi GTest::gtest)
target_compile_definitions(pulmo_fsi_testsupport PRIVATE PULMO_BINARY_DIR="${CMAKE_BINARY_DIR}")
pulmo_set_warnings(pulmo_fsi_testsupport)
# Tests that run Simulation in-process need PETSc around them; tests that drive the
# executable (mpirun inside) must not initialise MPI themselves.
add_library(pulmo_fsi_petsc_main OBJECT support/petsc_main.cpp)
target_link_libraries(pulmo_fsi_petsc_main PUBLIC pulmo_fsi GTest::gtest)

pulmo_add_test(NAME unit.fsi.kernels SOURCES kernels_test.cpp LIBS pulmo_fsi_testsupport pulmo_fsi_petsc_main LABELS unit TIMEOUT 60)
pulmo_add_test(NAME unit.fsi.poiseuille SOURCES poiseuille_test.cpp LIBS pulmo_fsi_testsupport pulmo_fsi_petsc_main LABELS unit TIMEOUT 300)
pulmo_add_test(NAME unit.fsi.resistive_layer SOURCES resistive_layer_test.cpp LIBS pulmo_fsi_testsupport pulmo_fsi_petsc_main LABELS unit TIMEOUT 300)
pulmo_add_test(NAME unit.fsi.optimisations SOURCES optimisations_test.cpp LIBS pulmo_fsi_testsupport pulmo_fsi_petsc_main LABELS unit TIMEOUT 300)
pulmo_add_test(NAME unit.fsi.implicit_coupling SOURCES implicit_coupling_test.cpp LIBS pulmo_fsi_testsupport pulmo_fsi_petsc_main LABELS unit TIMEOUT 300)
pulmo_add_test(NAME unit.fsi.bad_inputs SOURCES bad_inputs_test.cpp LIBS pulmo_fsi_testsupport pulmo_fsi_petsc_main LABELS unit TIMEOUT 300)

# Poiseuille on a pipe meshed by pulmo-surface -> pulmo-tetmesh -> pulmo-tet2hex, solved by
# the pulmo-fsi executable (no MPI in the test itself); needs those stages in PULMO_AREAS.
if(TARGET pulmo-surface AND TARGET pulmo-tetmesh AND TARGET pulmo-tet2hex)
  pulmo_add_test(NAME unit.fsi.poiseuille_stages SOURCES poiseuille_pipeline_test.cpp LIBS pulmo_fsi_testsupport
    LABELS unit TIMEOUT 900)
  add_dependencies(unit.fsi.poiseuille_stages pulmo-surface pulmo-tetmesh pulmo-tet2hex pulmo-fsi)
  # Womersley flow (alpha 4) on such a pipe: the unsteady check of make test.
  pulmo_add_test(NAME unit.fsi.womersley SOURCES womersley_test.cpp LIBS pulmo_fsi_testsupport
    LABELS unit TIMEOUT 900)
  add_dependencies(unit.fsi.womersley pulmo-surface pulmo-tetmesh pulmo-tet2hex pulmo-fsi)
  # Two resistance outlets on a Y meshed by Pulmo's stages: the split against the network.
  pulmo_add_test(NAME unit.fsi.outlets_y SOURCES outlets_y_test.cpp LIBS pulmo_fsi_testsupport
    LABELS unit TIMEOUT 600)
  target_compile_definitions(unit.fsi.outlets_y PRIVATE PULMO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(unit.fsi.outlets_y pulmo-tetmesh pulmo-tet2hex pulmo-fsi)
endif()

# Writes test pipes for bench.sh and scripts (not a pipeline stage).
add_executable(fsi-pipe-mesh support/pipe_mesh_main.cpp)
target_link_libraries(fsi-pipe-mesh PRIVATE pulmo_fsi_testsupport)
pulmo_set_warnings(fsi-pipe-mesh)
# CPU time of the optimised and the reference element kernel (bench.sh's before/after table).
add_executable(fsi-kernel-bench support/kernel_bench_main.cpp)
target_link_libraries(fsi-kernel-bench PRIVATE pulmo_fsi)
pulmo_set_warnings(fsi-kernel-bench)
# A flat three-leaflet valve across that pipe (bench.sh's valve case); needs the valve library.
if(PULMO_FSI_WITH_VALVE AND EXISTS ${PROJECT_SOURCE_DIR}/solver/fsi/valve/CMakeLists.txt)
  add_executable(fsi-disc-valve support/disc_valve_main.cpp)
  target_link_libraries(fsi-disc-valve PRIVATE pulmo_fsi_testsupport)
  pulmo_set_warnings(fsi-disc-valve)
endif()
# Resistance and RCR outlets on a pipe against their analytic flow and time constant.
pulmo_add_test(NAME unit.fsi.outlets SOURCES outlets_test.cpp LIBS pulmo_fsi_testsupport pulmo_fsi_petsc_main LABELS unit TIMEOUT 300)
# Two-way 3D-0D coupling on that pipe: RC discharge, closed-loop conservation, restart.
pulmo_add_test(NAME unit.fsi.circulation_coupling SOURCES circulation_coupling_test.cpp LIBS pulmo_fsi_testsupport pulmo_fsi_petsc_main LABELS unit TIMEOUT 600)
# The time steps' coefficients, error estimate and controller on scalar ODEs (no PETSc).
pulmo_add_test(NAME unit.fsi.time_stepper SOURCES time_stepper_test.cpp LIBS pulmo_fsi LABELS unit TIMEOUT 60)
# Adaptive steps and BDF2 in the time loop: landing, accuracy against fine fixed steps, exact restart.
pulmo_add_test(NAME unit.fsi.time_stepping SOURCES time_stepping_test.cpp LIBS pulmo_fsi_testsupport pulmo_fsi_petsc_main LABELS unit TIMEOUT 300)
target_compile_definitions(unit.fsi.time_stepping PRIVATE PULMO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

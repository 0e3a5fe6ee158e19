# pulmo-fsi unit tests. support/ holds the structured pipe meshes and the in-process
# runner that the mpi, validation and bench folders of fsi reuse.
add_library(pulmo_fsi_testsupport STATIC support/pipe_mesh.cpp support/run_case.cpp)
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
pulmo_add_test(NAME unit.fsi.bad_inputs SOURCES bad_inputs_test.cpp LIBS pulmo_fsi_testsupport pulmo_fsi_petsc_main LABELS unit TIMEOUT 300)

# Writes test pipes for bench.sh and scripts (not a pipeline stage).
add_executable(fsi-pipe-mesh support/pipe_mesh_main.cpp)
target_link_libraries(fsi-pipe-mesh PRIVATE pulmo_fsi_testsupport)
pulmo_set_warnings(fsi-pipe-mesh)

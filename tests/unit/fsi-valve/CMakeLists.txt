# Unit tests of the valve library of pulmo-fsi (solver/fsi/valve): geometry, curvature,
# surface I/O, the valve ODE and its integrals, valve events. Seconds in all.
pulmo_add_test(NAME unit.fsi-valve
  SOURCES test_level_set.cpp test_curvature.cpp test_dynamics.cpp test_surface_io.cpp
          test_full_fsi_signs.cpp
  LIBS pulmo_fsi_valve LABELS unit)
# A timing program, not a test (tests assert no timings): build-dir/bin/bench-fsi-valve-level-set
add_executable(bench-fsi-valve-level-set bench_level_set.cpp)
target_link_libraries(bench-fsi-valve-level-set PRIVATE pulmo_fsi_valve)
pulmo_set_warnings(bench-fsi-valve-level-set)

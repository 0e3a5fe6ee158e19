pulmo_add_test(NAME unit.valve-place
  SOURCES test_registration.cpp test_smoothing.cpp test_placement.cpp test_stage.cpp test_synthetic_patients.cpp
          test_folds.cpp synthetic_valve.cpp
  LIBS pulmo_valve LABELS unit TIMEOUT 300)
add_dependencies(unit.valve-place pulmo-valve-place pulmo-valve-open)

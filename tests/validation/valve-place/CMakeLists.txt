# Placement errors against landmark noise 0..1 mm (prints a table): label validation.
pulmo_add_test(NAME validation.valve-place.noise
  SOURCES test_noise_table.cpp ${CMAKE_SOURCE_DIR}/tests/unit/valve-place/synthetic_valve.cpp
  LIBS pulmo_valve LABELS validation TIMEOUT 1200)

pulmo_add_test(NAME unit.valve-open
  SOURCES test_opening.cpp ${CMAKE_SOURCE_DIR}/tests/unit/valve-place/synthetic_valve.cpp
  LIBS pulmo_valve LABELS unit TIMEOUT 300)

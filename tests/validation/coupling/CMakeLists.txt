# Two-way 3D-0D coupling on patient-a (make validate; never part of make test): one-way
# against two-way at dt = 4 ms and 1e-4 s, and two coupled beats (two_way.sh, about an
# hour on 2 cores). Skipped (77) without the demo inputs (make patient CASE=data/cases/patient-a RES=demo).
pulmo_add_script_test(NAME validation.coupling.two_way
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/two_way.sh ${CMAKE_BINARY_DIR}
  LABELS validation TIMEOUT 10800)
set_tests_properties(validation.coupling.two_way PROPERTIES SKIP_RETURN_CODE 77)

# Scenario Full FSI at demo resolution: long pulmo-fsi runs (make validate; never
# part of make test). full_fsi.sh runs the case's calibrated valve parameters, the half time
# step and eta = 1 / eta = 0, then full_fsi_checks.py (event checks, thesis figure 4.11 PNG).
# Skipped (77) without the case's demo inputs (make patient CASE=... RES=demo).
foreach(case patient-a patient-b)
  pulmo_add_script_test(NAME validation.fsi-valve.full_fsi.${case}
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/full_fsi.sh ${CMAKE_BINARY_DIR} ${case} demo
    LABELS validation TIMEOUT 14400)
  set_tests_properties(validation.fsi-valve.full_fsi.${case} PROPERTIES SKIP_RETURN_CODE 77)
endforeach()

# Scenario Full FSI at demo resolution: long pulmo-fsi runs (make validate; never
# part of make test). full_fsi.sh runs the case's calibrated valve parameters, the half time
# step and eta = 1 / eta = 0, then full_fsi_checks.py (event checks, thesis figure 4.11 PNG).
# Skipped (77) without the case's demo inputs (make patient CASE=... RES=demo).
# patient-b is the calibration case: its run repeats the calibration's targets, hence the
# name 'reproduction'; patient-a is held out (full_fsi_checks.py says which in its verdict).
foreach(pair "patient-a;full_fsi" "patient-b;full_fsi_reproduction")
  list(GET pair 0 case)
  list(GET pair 1 kind)
  pulmo_add_script_test(NAME validation.fsi-valve.${kind}.${case}
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/full_fsi.sh ${CMAKE_BINARY_DIR} ${case} demo
    LABELS validation TIMEOUT 14400)
  set_tests_properties(validation.fsi-valve.${kind}.${case} PROPERTIES SKIP_RETURN_CODE 77)
endforeach()
# The time-step study of the events on patient-a (held out) at demo resolution: the demo's
# dt (4 ms) and 2, 1, 0.5 and 0.1 ms; the checks tabulate the events per dt into
# build/tests/fsi-valve-validation/patient-a/dt-study/checks-patient-a.json.
pulmo_add_script_test(NAME validation.fsi-valve.dt_study.patient-a
  COMMAND ${CMAKE_COMMAND} -E env "FULL_FSI_RUNS=calibrated dt2 dt1 dt0.5 dt0.1"
          "FULL_FSI_CHECKS_OUT=${CMAKE_BINARY_DIR}/tests/fsi-valve-validation/patient-a/dt-study"
          bash ${CMAKE_CURRENT_SOURCE_DIR}/full_fsi.sh ${CMAKE_BINARY_DIR} patient-a demo
  LABELS validation TIMEOUT 14400)
set_tests_properties(validation.fsi-valve.dt_study.patient-a PROPERTIES SKIP_RETURN_CODE 77)
# The shipped (patient-b) valve parameters held out: patient-a, the five generated patients
# L1-L5 and patient-b as the reproduction, each through `make patient RES=demo` with no option
# set, and patient-a at thesis resolution (dt = 0.1 ms) when its thesis inputs exist
# (make patient CASE=data/cases/patient-a RES=thesis; PULMO_VALVE_INPUTS as for full_fsi.sh).
# held_out.py tabulates the events against the thesis's ranges into
# build/tests/fsi-valve-validation/held-out/held-out.json.
if(TARGET pulmo-synth)
  pulmo_add_script_test(NAME validation.fsi-valve.held_out
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/held_out.py ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}
            ${CMAKE_BINARY_DIR}/tests/fsi-valve-validation/held-out
    LABELS validation TIMEOUT 7200)
endif()

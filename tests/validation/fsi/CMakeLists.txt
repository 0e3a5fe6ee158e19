# Long pulmo-fsi runs (make validate; never part of make test).
# The third refinement level of the Poiseuille convergence study.
add_test(NAME validation.fsi.poiseuille_rate COMMAND unit.fsi.poiseuille --gtest_filter=*SecondOrder*)
set_tests_properties(validation.fsi.poiseuille_rate PROPERTIES LABELS validation TIMEOUT 1800
  ENVIRONMENT "${PULMO_TEST_ENV};PULMO_FSI_LONG=1")
# The same study on pipes meshed by Pulmo's own stages: the third level (surface edge
# 1.25 mm, 163 thousand hexahedra, 4.3 GB, 14 min CPU) is too slow for make test; pulmo-post's
# wall shear stress on the valve-less pipe is checked to 2 % on that level too.
if(TARGET unit.fsi.poiseuille_stages)
  add_test(NAME validation.fsi.poiseuille_stages_rate COMMAND unit.fsi.poiseuille_stages
           --gtest_filter=*SecondOrder*:*ValvelessPipe*)
  set_tests_properties(validation.fsi.poiseuille_stages_rate PROPERTIES LABELS validation TIMEOUT 7200
    ENVIRONMENT "${PULMO_TEST_ENV};PULMO_FSI_LONG=1")
endif()
# Womersley flow at alpha 4 (0.5 mm surface edge) and 10, and BDF1's time-step study
# (womersley_test.cpp).
if(TARGET unit.fsi.womersley)
  # gtest's JSON output carries the figures (RecordProperty) into tests/validation/report.py.
  add_test(NAME validation.fsi.womersley COMMAND unit.fsi.womersley --gtest_filter=*Alpha4*:*Alpha10*:*FirstOrder*
           --gtest_output=json:${CMAKE_BINARY_DIR}/tests/fsi-validation/womersley/womersley.json)
  set_tests_properties(validation.fsi.womersley PROPERTIES LABELS validation TIMEOUT 7200
    ENVIRONMENT "${PULMO_TEST_ENV};PULMO_FSI_LONG=1")
  # The inlet treatments on the pipe (solver/fsi/README.md "Pressure inlets"), about 6 minutes.
  add_test(NAME validation.fsi.womersley_inlets COMMAND unit.fsi.womersley --gtest_filter=*InletTreatments*
           --gtest_output=json:${CMAKE_BINARY_DIR}/tests/fsi-validation/womersley/inlets.json)
  set_tests_properties(validation.fsi.womersley_inlets PROPERTIES LABELS validation TIMEOUT 3600
    ENVIRONMENT "${PULMO_TEST_ENV};PULMO_FSI_LONG=1")
endif()
# Scenario Trial (thesis 4.3) on the synthetic patients at demo resolution: runs the
# pipeline's stages (make -f pipeline/stages.mk trial) into build/tests/fsi-validation/<case>
# and checks slice velocity, mass balance, bifurcation pressure and the closed valve's
# pressure-drop band (scenario_trial.sh). Skipped (77) in a build without every stage
# unless PULMO_STAGES_BIN names a bin folder that has the missing ones.
foreach(case patient-a patient-b)
  pulmo_add_script_test(NAME validation.fsi.scenario_trial.${case}
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scenario_trial.sh ${CMAKE_BINARY_DIR} ${case} demo
    LABELS validation TIMEOUT 7200)
  set_tests_properties(validation.fsi.scenario_trial.${case} PROPERTIES SKIP_RETURN_CODE 77)
endforeach()
# The inlet treatments on patient-a's demo inputs (inlet_treatments.sh; needs make demo first).
pulmo_add_script_test(NAME validation.fsi.inlet_treatments.patient-a
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/inlet_treatments.sh ${CMAKE_BINARY_DIR} patient-a
  LABELS validation TIMEOUT 3600)
set_tests_properties(validation.fsi.inlet_treatments.patient-a PROPERTIES SKIP_RETURN_CODE 77)
# The same at thesis resolution (the thesis mesh, make patient CASE=data/cases/patient-a
# RES=thesis), at dt = 1 ms (the events' time-step study: within 0.5 ms of 0.1 ms).
pulmo_add_script_test(NAME validation.fsi.inlet_treatments.patient-a.thesis
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/inlet_treatments.sh ${CMAKE_BINARY_DIR} patient-a thesis 0.001
  LABELS validation TIMEOUT 7200)
set_tests_properties(validation.fsi.inlet_treatments.patient-a.thesis PROPERTIES SKIP_RETURN_CODE 77)
# Adaptive steps (issue 22): patient-a at thesis resolution, systole with the prescribed and
# the Full FSI valve, fixed dt = 1e-4 s against adaptive BDF1 and BDF2, and a full beat
# against fixed 5e-4 s (adaptive_steps.sh; needs make patient CASE=data/cases/patient-a
# RES=thesis's inputs; about 75 minutes on 2 cores).
pulmo_add_script_test(NAME validation.fsi.adaptive_steps.patient-a.thesis
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/adaptive_steps.sh ${CMAKE_BINARY_DIR} patient-a thesis
  LABELS validation TIMEOUT 14400)
set_tests_properties(validation.fsi.adaptive_steps.patient-a.thesis PROPERTIES SKIP_RETURN_CODE 77)
# The Full FSI preset (solver/fsi/presets/adaptive-full-fsi.prm, chosen on patient-a) on a
# case it was not chosen on: patient-b at thesis resolution, the fixed 0.1 ms systole against
# the preset with BDF2 and BDF1 (needs make patient CASE=data/cases/patient-b RES=thesis's
# inputs; about 15 minutes on 2 cores, its 0.1 ms run 11).
pulmo_add_script_test(NAME validation.fsi.adaptive_steps.patient-b.thesis
  COMMAND env ADAPTIVE_HELD_OUT=1 ADAPTIVE_PARTS=systole ADAPTIVE_VALVES=full-fsi
          bash ${CMAKE_CURRENT_SOURCE_DIR}/adaptive_steps.sh ${CMAKE_BINARY_DIR} patient-b thesis
  LABELS validation TIMEOUT 7200)
set_tests_properties(validation.fsi.adaptive_steps.patient-b.thesis PROPERTIES SKIP_RETURN_CODE 77)

# Long pulmo-fsi runs (make validate; never part of make test).
# The third refinement level of the Poiseuille convergence study.
add_test(NAME validation.fsi.poiseuille_rate COMMAND unit.fsi.poiseuille --gtest_filter=*SecondOrder*)
set_tests_properties(validation.fsi.poiseuille_rate PROPERTIES LABELS validation TIMEOUT 1800
  ENVIRONMENT "${PULMO_TEST_ENV};PULMO_FSI_LONG=1")
# Scenario Trial on the synthetic patient (thesis 4.3); skipped (77) while its inputs
# (hex mesh, placed valve, bc.csv from the other stages) do not exist.
pulmo_add_script_test(NAME validation.fsi.scenario_trial
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scenario_trial.sh ${CMAKE_BINARY_DIR} patient-a
  LABELS validation TIMEOUT 7200)
set_tests_properties(validation.fsi.scenario_trial PROPERTIES SKIP_RETURN_CODE 77)

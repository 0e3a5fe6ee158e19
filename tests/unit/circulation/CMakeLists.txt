# pulmo-circulation: the model, RK4, analysis, presets, calibration machinery, sweep.
pulmo_add_test(NAME unit.circulation
  SOURCES test_model.cpp test_run.cpp test_parameters.cpp test_tools.cpp
  LIBS pulmo_circulation LABELS unit TIMEOUT 120)
# The stage from the shell: exit codes and messages for bad parameters, no partial
# output, a blow-up exits 3, presets and --print-parameters, a one-beat run and its files.
pulmo_add_script_test(NAME unit.circulation.cli LABELS unit TIMEOUT 120
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli.sh $<TARGET_FILE:pulmo-circulation>)

pulmo_add_test(NAME unit.pipeline SOURCES test_params.cpp test_basics.cpp test_compare.cpp LABELS unit)
# The stage contract seen from the shell: exit codes, one-line messages, no partial output.
pulmo_add_script_test(NAME unit.pipeline.stage_contract LABELS unit
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/stage_contract.sh ${CMAKE_BINARY_DIR}/bin)
add_dependencies(unit.pipeline pulmo-compare)

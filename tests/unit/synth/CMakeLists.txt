pulmo_add_test(NAME unit.synth SOURCES test_artery.cpp test_valve.cpp test_registration.cpp LIBS pulmo_synth LABELS unit TIMEOUT 300)
pulmo_add_script_test(NAME unit.synth.cli_errors LABELS unit
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_errors.sh ${CMAKE_BINARY_DIR}/bin)
add_dependencies(unit.synth pulmo-synth)
# The tree preset: Murray's law, outlet counts, a coarse tree's openings.
pulmo_add_test(NAME unit.synth.tree SOURCES test_tree.cpp LIBS pulmo_synth LABELS unit TIMEOUT 300)

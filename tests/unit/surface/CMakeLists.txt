# pulmo-surface: library tests (synthetic tubes, shared/data surfaces) and the stage's
# refusals of bad inputs (exit code 1, one line).
pulmo_add_test(NAME unit.surface SOURCES test_surface.cpp LIBS pulmo_surface LABELS unit TIMEOUT 300)
pulmo_add_test(NAME unit.surface.bad_inputs SOURCES test_bad_inputs.cpp LIBS pulmo_surface LABELS unit TIMEOUT 300)
add_dependencies(unit.surface.bad_inputs pulmo-surface)

# pulmo-tetmesh: library tests (surface checks, TetGen, diagnosis) and the stage's exit codes.
add_executable(make_test_surface make_test_surface.cpp)
target_link_libraries(make_test_surface PRIVATE pulmo_pipeline)
pulmo_set_warnings(make_test_surface)
set_target_properties(make_test_surface PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)

pulmo_add_test(NAME unit.tetmesh SOURCES test_tetmesh.cpp LIBS pulmo_tetmesh LABELS unit TIMEOUT 300)
pulmo_add_script_test(NAME unit.tetmesh.bad_inputs LABELS unit TIMEOUT 240
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bad_inputs.sh ${CMAKE_BINARY_DIR}/bin
          $<TARGET_FILE:make_test_surface>)
add_dependencies(unit.tetmesh pulmo-tetmesh make_test_surface)

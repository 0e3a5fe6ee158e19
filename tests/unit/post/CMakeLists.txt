# pulmo-post: analytic checks (unit), and the stage read back by ParaView's own Python.
add_library(post_synthetic STATIC synthetic_run.cpp)
target_link_libraries(post_synthetic PUBLIC pulmo_pipeline)
target_include_directories(post_synthetic PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
pulmo_set_warnings(post_synthetic)

add_executable(post-synthetic-run synthetic_run_main.cpp)
target_link_libraries(post-synthetic-run PRIVATE post_synthetic)
pulmo_set_warnings(post-synthetic-run)

pulmo_add_test(NAME unit.post SOURCES test_post.cpp LIBS pulmo_post post_synthetic LABELS unit TIMEOUT 300)

pulmo_add_script_test(NAME unit.post.paraview_readback LABELS unit TIMEOUT 300
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/paraview_readback.sh ${CMAKE_BINARY_DIR}/bin)
pulmo_add_script_test(NAME unit.post.bad_inputs LABELS unit TIMEOUT 300
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bad_inputs.sh ${CMAKE_BINARY_DIR}/bin)
pulmo_add_test(NAME unit.post.valve_band SOURCES test_valve_band.cpp LIBS pulmo_post post_synthetic LABELS unit TIMEOUT 300)
# pulmo-post's band equals pulmo-fsi's (one valve geometry, pipeline/valve).
if(TARGET pulmo_fsi_testsupport)
  pulmo_add_test(NAME unit.post.band_matches_solver SOURCES test_band_matches_solver.cpp
    LIBS pulmo_post pulmo_fsi_testsupport pulmo_fsi_petsc_main LABELS unit TIMEOUT 120)
endif()

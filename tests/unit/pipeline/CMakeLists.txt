pulmo_add_test(NAME unit.pipeline SOURCES test_params.cpp test_basics.cpp test_compare.cpp test_io.cpp test_valve_events.cpp
  LABELS unit)
# A stand-in stage with parameters, for the contract seen from the shell.
add_executable(pulmo-contract-check contract_stage.cpp)
target_link_libraries(pulmo-contract-check PRIVATE pulmo_pipeline)
pulmo_set_warnings(pulmo-contract-check)
pulmo_add_script_test(NAME unit.pipeline.stage_contract LABELS unit
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/stage_contract.sh ${CMAKE_BINARY_DIR}/bin
          $<TARGET_FILE:pulmo-contract-check>)
# XDMF + HDF5 written on 1 and 3 ranks, read back by ParaView's own Python.
add_executable(write-xdmf-example write_xdmf_example.cpp)
target_link_libraries(write-xdmf-example PRIVATE pulmo_pipeline)
pulmo_set_warnings(write-xdmf-example)
pulmo_add_script_test(NAME unit.pipeline.xdmf_paraview LABELS unit
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/xdmf_paraview.sh $<TARGET_FILE:write-xdmf-example> 1)
pulmo_add_script_test(NAME mpi.pipeline.xdmf_paraview_3ranks LABELS mpi
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/xdmf_paraview.sh $<TARGET_FILE:write-xdmf-example> 3)
# pipeline/pulmo_prm.py, the scripts' one .prm reader: stdlib unittest.
pulmo_add_script_test(NAME unit.pipeline.pulmo_prm LABELS unit
  COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_pulmo_prm.py)
# No committed file holds the checkout's absolute path (or a machine path in data/).
pulmo_add_script_test(NAME unit.pipeline.no_absolute_paths LABELS unit SKIP_RETURN_CODE 77
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/no_absolute_paths.sh ${CMAKE_SOURCE_DIR})
# pipeline/outlet_models.py, the outlets' maps of pipeline/stages.mk: stdlib unittest.
pulmo_add_script_test(NAME unit.pipeline.outlet_models LABELS unit
  COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_outlet_models.py)

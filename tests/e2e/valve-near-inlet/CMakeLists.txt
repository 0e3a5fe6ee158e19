# pulmo-post on a valve about one inlet radius from the inlet (run.sh): the automatic
# control volumes are moved and shrunk to fit instead of refusing the run.
pulmo_add_script_test(NAME e2e.valve_near_inlet
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run.sh ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}/bin
          ${CMAKE_BINARY_DIR}/e2e-out/valve-near-inlet
  LABELS "e2e;mpi" TIMEOUT 600)

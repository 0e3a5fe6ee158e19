# SimVascular's aorta-iliac surface through surface -> tetmesh -> tet2hex -> fsi (no valve)
# -> post (run.sh); skipped where ../shared/data is absent (the surface is not ours to ship).
pulmo_add_script_test(NAME e2e.sv_aorta_iliac
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run.sh ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}/bin
          ${CMAKE_BINARY_DIR}/e2e-out/sv-aorta-iliac
  LABELS "e2e;mpi" TIMEOUT 600 SKIP_RETURN_CODE 77)

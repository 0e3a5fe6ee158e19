# The whole pipeline on a tiny synthetic patient (tests/e2e/README.md): pulmo-synth ->
# circulation -> surface -> tetmesh -> tet2hex -> valve-place -> valve-open -> fsi (2 ranks)
# -> post, through pipeline/stages.mk, then the key outputs and c(t) against expected/c.csv.
pulmo_add_script_test(NAME e2e.tiny
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run.sh check ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}/bin
          ${CMAKE_BINARY_DIR}/e2e-out/tiny
  LABELS "e2e;mpi" TIMEOUT 600)
set_tests_properties(e2e.tiny PROPERTIES FIXTURES_SETUP e2e_tiny_run)

# The embedded tree case from its STL alone through every stage (run.sh, check_tree.py):
# landmarks found, unit inferred, 16 outlets meshed and all carrying flow, post with no option.
pulmo_add_script_test(NAME e2e.tree
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run.sh ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}/bin
          ${CMAKE_BINARY_DIR}/e2e-out/tree
  LABELS "e2e;mpi" TIMEOUT 900)

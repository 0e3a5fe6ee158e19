# Golden-file stage tests. A case is a folder tests/golden/<stage>/<case>/ holding
#   args          the stage's command line; {case} is this folder, {out} the output folder
#   outputs       the output files to compare, one per line
#   expected/     the stored expected outputs (written only by `make golden-update`)
#   tolerances/   <output>.json, the per-field tolerance file pulmo-compare reads
#   np            optional: the number of MPI ranks to run the stage with
# An args file that names {shared} (../shared/data beside the checkout: surfaces Pulmo may not
# redistribute) is skipped, with its reason, in a clone without it.
# Adding a case is adding a folder: this function registers every one it finds.
function(pulmo_add_golden_tests)
  file(GLOB case_args CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/golden/*/*/args)
  list(SORT case_args)
  foreach(args ${case_args})
    get_filename_component(case_dir ${args} DIRECTORY)
    get_filename_component(case ${case_dir} NAME)
    get_filename_component(stage_dir ${case_dir} DIRECTORY)
    get_filename_component(stage ${stage_dir} NAME)
    pulmo_area_enabled(${stage} enabled)
    if(NOT enabled)
      continue()
    endif()
    set(labels golden)
    if(EXISTS ${case_dir}/np)
      list(APPEND labels mpi)
    endif()
    add_test(NAME golden.${stage}.${case}
      COMMAND bash ${CMAKE_SOURCE_DIR}/tests/golden/run-golden.sh check ${stage} ${case_dir}
              ${CMAKE_BINARY_DIR}/bin ${CMAKE_BINARY_DIR}/golden-out/${stage}/${case})
    set_tests_properties(golden.${stage}.${case} PROPERTIES LABELS "${labels}" TIMEOUT 600
      ENVIRONMENT "${PULMO_TEST_ENV}" SKIP_RETURN_CODE 77)
  endforeach()
endfunction()

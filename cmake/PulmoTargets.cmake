# How Pulmo's own targets are declared: executables land in build/bin, our code
# compiles with warnings as errors, third-party headers are SYSTEM (not ours to fix).

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(PULMO_WARNINGS -Wall -Wextra -Wpedantic -Wshadow=local -Wno-unused-parameter -Werror)

function(pulmo_set_warnings target)
  target_compile_options(${target} PRIVATE ${PULMO_WARNINGS})
endfunction()

# pulmo_add_library(NAME name SOURCES ... LIBS ...)
function(pulmo_add_library)
  cmake_parse_arguments(A "" "NAME" "SOURCES;LIBS" ${ARGN})
  add_library(${A_NAME} STATIC ${A_SOURCES})
  target_include_directories(${A_NAME} PUBLIC ${CMAKE_SOURCE_DIR})
  target_link_libraries(${A_NAME} PUBLIC ${A_LIBS})
  pulmo_set_warnings(${A_NAME})
endfunction()

# pulmo_add_stage(NAME pulmo-x SOURCES main.cpp LIBS ...): one executable of the pipeline.
function(pulmo_add_stage)
  cmake_parse_arguments(A "" "NAME" "SOURCES;LIBS" ${ARGN})
  add_executable(${A_NAME} ${A_SOURCES})
  target_link_libraries(${A_NAME} PRIVATE ${A_LIBS} pulmo_pipeline)
  pulmo_set_warnings(${A_NAME})
  set_property(GLOBAL APPEND PROPERTY PULMO_STAGES ${A_NAME})
endfunction()

# pulmo_add_test(NAME n SOURCES ... LIBS ... LABELS unit [NP 3] [TIMEOUT s])
# A GoogleTest executable registered with ctest; NP > 1 runs it under mpirun.
function(pulmo_add_test)
  cmake_parse_arguments(A "" "NAME;NP;TIMEOUT" "SOURCES;LIBS;LABELS;ARGS" ${ARGN})
  add_executable(${A_NAME} ${A_SOURCES})
  target_link_libraries(${A_NAME} PRIVATE ${A_LIBS} pulmo_pipeline GTest::gtest GTest::gtest_main)
  target_compile_definitions(${A_NAME} PRIVATE
    PULMO_SOURCE_DIR="${CMAKE_SOURCE_DIR}" PULMO_BINARY_DIR="${CMAKE_BINARY_DIR}")
  pulmo_set_warnings(${A_NAME})
  if(NOT A_LABELS)
    set(A_LABELS unit)
  endif()
  if(NOT A_TIMEOUT)
    set(A_TIMEOUT 300)
  endif()
  if(A_NP AND A_NP GREATER 1)
    add_test(NAME ${A_NAME} COMMAND ${PULMO_MPIRUN} -np ${A_NP} $<TARGET_FILE:${A_NAME}> ${A_ARGS})
  else()
    add_test(NAME ${A_NAME} COMMAND ${A_NAME} ${A_ARGS})
  endif()
  set_tests_properties(${A_NAME} PROPERTIES LABELS "${A_LABELS}" TIMEOUT ${A_TIMEOUT}
    ENVIRONMENT "${PULMO_TEST_ENV}")
endfunction()

# Tests run as root on a 2-core machine: OpenMPI must be told both.
set(PULMO_TEST_ENV "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1;PULMO_BIN=${CMAKE_BINARY_DIR}/bin;PULMO_SOURCE_DIR=${CMAKE_SOURCE_DIR}")
set(PULMO_MPIRUN ${MPIEXEC_PROGRAM} --oversubscribe)

# pulmo_add_script_test(NAME n COMMAND ... LABELS ... [TIMEOUT s] [SKIP_RETURN_CODE c]): a
# shell-level test; a script that exits with c (77 by convention) is reported as skipped,
# with the reason it printed.
function(pulmo_add_script_test)
  cmake_parse_arguments(A "" "NAME;TIMEOUT;SKIP_RETURN_CODE" "COMMAND;LABELS" ${ARGN})
  if(NOT A_TIMEOUT)
    set(A_TIMEOUT 300)
  endif()
  add_test(NAME ${A_NAME} COMMAND ${A_COMMAND})
  set_tests_properties(${A_NAME} PROPERTIES LABELS "${A_LABELS}" TIMEOUT ${A_TIMEOUT}
    ENVIRONMENT "${PULMO_TEST_ENV}")
  if(A_SKIP_RETURN_CODE)
    set_tests_properties(${A_NAME} PROPERTIES SKIP_RETURN_CODE ${A_SKIP_RETURN_CODE})
  endif()
endfunction()

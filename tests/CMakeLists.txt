# Test suites, by ctest label:
#   unit        function-level tests of one library (fast)
#   golden      stage runs compared with stored outputs (tests/golden/<stage>/<case>/)
#   mpi         tests that run on several ranks
#   e2e         the whole pipeline on a tiny case
#   validation  long verification runs (make validate), never part of make test
# Each suite folder holds one subfolder per area; a subfolder with a CMakeLists.txt is
# picked up here, so an area adds its tests without editing this file.
foreach(suite unit mpi e2e validation bench)
  file(GLOB areas CONFIGURE_DEPENDS LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/${suite}/*)
  list(SORT areas)
  foreach(dir ${areas})
    get_filename_component(area ${dir} NAME)
    pulmo_area_enabled(${area} enabled)
    if(enabled AND EXISTS ${dir}/CMakeLists.txt)
      add_subdirectory(${dir})
    endif()
  endforeach()
endforeach()
pulmo_add_golden_tests()

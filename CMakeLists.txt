cmake_minimum_required(VERSION 3.22)
# C is enabled because Debian's parallel HDF5 is found through its C wrapper.
project(Pulmo VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_SOURCE_DIR}/cmake)
include(PulmoDependencies)   # every third-party package, with the Debian package to install
include(PulmoTargets)        # pulmo_add_stage / pulmo_add_unit_test / warnings
include(PulmoGolden)         # pulmo_add_golden_tests

enable_testing()

# PULMO_AREAS (a list of stage folder names, e.g. "surface;tetmesh") builds only those
# stages and their tests; empty builds everything. For working on one stage quickly.
set(PULMO_AREAS "" CACHE STRING "Stage folders to build (empty: all)")
function(pulmo_area_enabled name out)
  if(NOT PULMO_AREAS OR name IN_LIST PULMO_AREAS OR name STREQUAL "pipeline")
    set(${out} TRUE PARENT_SCOPE)
  else()
    set(${out} FALSE PARENT_SCOPE)
  endif()
endfunction()

add_subdirectory(pipeline)
# Every stage folder with a CMakeLists.txt is built: a new stage needs no edit here.
foreach(wing preprocess solver postprocess)
  file(GLOB stage_dirs CONFIGURE_DEPENDS LIST_DIRECTORIES true ${CMAKE_SOURCE_DIR}/${wing}/*)
  list(SORT stage_dirs)
  foreach(dir ${stage_dirs})
    get_filename_component(area ${dir} NAME)
    pulmo_area_enabled(${area} enabled)
    if(enabled AND EXISTS ${dir}/CMakeLists.txt)
      add_subdirectory(${dir})
    endif()
  endforeach()
endforeach()
add_subdirectory(tests)

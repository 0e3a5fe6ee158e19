# Third-party packages, all from Debian 12. Each failure names the package that
# `make deps` (pipeline/install-deps.sh) would install, so the fix is one command.

macro(pulmo_require found what package)
  if(NOT ${found})
    message(FATAL_ERROR "Pulmo needs ${what}: install the Debian package '${package}' "
                        "(run `make deps`, or `apt-get install ${package}`).")
  endif()
endmacro()

# pulmo_header_library(TARGET name HEADER h [SUFFIX dir] LIBRARY lib WHAT text PACKAGE pkg): an
# INTERFACE target for a C/C++ library that ships no CMake or pkg-config file, found by its
# header and its library, or the pulmo_require failure naming the Debian package.
function(pulmo_header_library)
  cmake_parse_arguments(A "" "TARGET;HEADER;SUFFIX;LIBRARY;WHAT;PACKAGE" "" ${ARGN})
  find_path(${A_TARGET}_INCLUDE_DIR ${A_HEADER} PATH_SUFFIXES ${A_SUFFIX})
  find_library(${A_TARGET}_LIBRARY ${A_LIBRARY})
  set(found FALSE)
  if(${A_TARGET}_INCLUDE_DIR AND ${A_TARGET}_LIBRARY)
    set(found TRUE)
  endif()
  pulmo_require(found "${A_WHAT}" "${A_PACKAGE}")
  add_library(${A_TARGET} INTERFACE)
  target_include_directories(${A_TARGET} SYSTEM INTERFACE ${${A_TARGET}_INCLUDE_DIR})
  target_link_libraries(${A_TARGET} INTERFACE ${${A_TARGET}_LIBRARY})
endfunction()

find_package(PkgConfig QUIET)
pulmo_require(PKG_CONFIG_FOUND "pkg-config" "pkg-config")

# MPI first: PETSc, HDF5 and VTK's MPI parts all use Debian's OpenMPI.
find_package(MPI QUIET COMPONENTS C CXX)
pulmo_require(MPI_FOUND "OpenMPI" "libopenmpi-dev")

# Debian ships the parallel HDF5 beside the serial one; ask for the parallel one.
set(HDF5_PREFER_PARALLEL TRUE)
find_package(HDF5 QUIET COMPONENTS C)
pulmo_require(HDF5_FOUND "parallel HDF5" "libhdf5-openmpi-dev")
if(NOT HDF5_IS_PARALLEL)
  message(FATAL_ERROR "Pulmo needs the parallel HDF5 build: install 'libhdf5-openmpi-dev' "
                      "(found a serial HDF5 at ${HDF5_INCLUDE_DIRS}).")
endif()
add_library(pulmo_hdf5 INTERFACE)
target_include_directories(pulmo_hdf5 SYSTEM INTERFACE ${HDF5_INCLUDE_DIRS})
target_link_libraries(pulmo_hdf5 INTERFACE ${HDF5_LIBRARIES} MPI::MPI_C)
target_compile_definitions(pulmo_hdf5 INTERFACE ${HDF5_DEFINITIONS})

# PETSc: Debian installs its pkg-config file under PETSC_DIR.
set(ENV{PKG_CONFIG_PATH} "/usr/lib/petsc/lib/pkgconfig:$ENV{PKG_CONFIG_PATH}")
pkg_check_modules(PETSC QUIET IMPORTED_TARGET PETSc)
pulmo_require(PETSC_FOUND "PETSc" "petsc-dev")

find_package(Eigen3 3.3 QUIET NO_MODULE)
pulmo_require(Eigen3_FOUND "Eigen 3" "libeigen3-dev")

find_package(CGAL QUIET)
pulmo_require(CGAL_FOUND "CGAL" "libcgal-dev")

pulmo_header_library(TARGET pulmo_tetgen HEADER tetgen.h LIBRARY tet WHAT "TetGen (libtet)" PACKAGE libtet1.5-dev)
target_compile_definitions(pulmo_tetgen INTERFACE TETLIBRARY)

# Scotch (Debian's petsc-dev depends on it): pulmo-fsi partitions with it in its deterministic
# mode, so that a parallel run is the same every time (solver/fsi/mesh/partition.cpp).
pulmo_header_library(TARGET pulmo_scotch HEADER scotch.h SUFFIX scotch LIBRARY scotch WHAT "Scotch (libscotch)"
                     PACKAGE libscotch-dev)

# Explicit components: without them Debian's VTK config demands Qt5.
set(PULMO_VTK_COMPONENTS
    CommonCore CommonDataModel CommonExecutionModel CommonTransforms CommonMath
    CommonComputationalGeometry
    IOXML IOLegacy IOGeometry IOPLY IOImage
    FiltersCore FiltersGeneral FiltersGeometry FiltersModeling FiltersSources
    FiltersExtraction FiltersPoints FiltersFlowPaths FiltersVerdict FiltersHybrid
    FiltersTexture
    RenderingCore RenderingOpenGL2 RenderingFreeType RenderingAnnotation
    InteractionStyle)
find_package(VTK 9.1 QUIET COMPONENTS ${PULMO_VTK_COMPONENTS})
pulmo_require(VTK_FOUND "VTK 9.1" "libvtk9-dev")

find_package(CLI11 QUIET CONFIG)
if(NOT CLI11_FOUND)
  find_path(CLI11_INCLUDE_DIR CLI/CLI.hpp)
  if(CLI11_INCLUDE_DIR)
    set(CLI11_FOUND TRUE)
    add_library(CLI11::CLI11 INTERFACE IMPORTED)
    target_include_directories(CLI11::CLI11 INTERFACE ${CLI11_INCLUDE_DIR})
  endif()
endif()
pulmo_require(CLI11_FOUND "CLI11" "libcli11-dev")

find_package(nlohmann_json 3 QUIET)
pulmo_require(nlohmann_json_FOUND "nlohmann-json" "nlohmann-json3-dev")

find_package(fmt QUIET)
pulmo_require(fmt_FOUND "fmt" "libfmt-dev")

pulmo_header_library(TARGET pulmo_muparser HEADER muParser.h SUFFIX muparser LIBRARY muparser WHAT "muparser"
                     PACKAGE libmuparser-dev)

find_package(GTest QUIET)
pulmo_require(GTest_FOUND "GoogleTest" "libgtest-dev")

find_program(MPIEXEC_PROGRAM NAMES mpirun mpiexec)
pulmo_require(MPIEXEC_PROGRAM "mpirun" "openmpi-bin")

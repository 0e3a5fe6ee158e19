# pulmo-fsi: the 3D fluid solver with the resistive immersed valve.
# valve/ (valve geometry and the valve ODE, no PETSc inside) is its own library, owned
# by the valve area; pulmo-fsi uses it when it exists (PULMO_HAVE_FSI_VALVE).
option(PULMO_FSI_WITH_VALVE "build pulmo-fsi with the valve library (solver/fsi/valve)" ON)
if(PULMO_FSI_WITH_VALVE AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/valve/CMakeLists.txt)
  add_subdirectory(valve)
endif()

# The solver as data flowing through it (docs/style.md): mesh -> dofs -> kernels ->
# assembly -> bc -> riis (valve terms) -> solve -> time -> io.
pulmo_add_library(NAME pulmo_fsi
  SOURCES mesh/hex_mesh.cpp mesh/partition.cpp
          dofs/dof_map.cpp
          kernels/q1_hex.cpp kernels/vms_element.cpp
          assembly/fluid_system.cpp
          bc/time_signal.cpp bc/boundary_conditions.cpp bc/circulation_link.cpp
          riis/immersed_surface.cpp riis/valve_motion.cpp riis/valve_band.cpp
          solve/linear_solver.cpp solve/low_rank_pc.cpp solve/pcd_pc.cpp
          time/simulation.cpp time/time_stepper.cpp
          io/checkpoint.cpp io/run_output.cpp
          fsi_parameters.cpp
  LIBS pulmo_pipeline pulmo_circulation pulmo_valve_geometry PkgConfig::PETSC MPI::MPI_CXX pulmo_hdf5 pulmo_muparser pulmo_scotch Eigen3::Eigen ${VTK_LIBRARIES})
if(TARGET pulmo_fsi_valve)
  target_link_libraries(pulmo_fsi PUBLIC pulmo_fsi_valve)
  target_compile_definitions(pulmo_fsi PUBLIC PULMO_HAVE_FSI_VALVE)
endif()

# The element kernels are compute-bound small-matrix products (Eigen fixed sizes): compiled
# for the building machine's vector unit they take a third less time (AVX2/FMA against
# SSE2, fsi-kernel-bench). Off for binaries that must run on other processors than the
# one that builds them (a cluster whose login node differs from its compute nodes).
option(PULMO_NATIVE_KERNELS "compile the fsi element kernels with -march=native" ON)
include(CheckCXXCompilerFlag)
check_cxx_compiler_flag(-march=native PULMO_HAS_MARCH_NATIVE)
if(PULMO_NATIVE_KERNELS AND PULMO_HAS_MARCH_NATIVE)
  # GCC 12 reports Eigen's AVX-512 intrinsics as maybe-uninitialized (a false positive of
  # its own headers, avx512fintrin.h), which -Werror would make fatal.
  set_source_files_properties(kernels/vms_element.cpp kernels/q1_hex.cpp PROPERTIES
    COMPILE_OPTIONS "-march=native;-Wno-maybe-uninitialized")
endif()

pulmo_add_stage(NAME pulmo-fsi SOURCES main.cpp LIBS pulmo_fsi)

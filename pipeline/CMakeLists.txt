# The pipeline library: what every stage shares (the stage contract, parameter files,
# boundary tags, units, provenance, atomic writes, file formats and their schemas).
set(version_cpp ${CMAKE_CURRENT_BINARY_DIR}/version.cpp)
add_custom_target(pulmo_version ALL
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -DOUTPUT=${version_cpp}
          -DPULMO_VERSION=${PROJECT_VERSION} -P ${CMAKE_CURRENT_SOURCE_DIR}/version.cmake
  BYPRODUCTS ${version_cpp}
  COMMENT "Recording the git commit")

pulmo_add_library(NAME pulmo_pipeline
  SOURCES atomic_file.cpp gnuplot.cpp log.cpp params.cpp provenance.cpp schemas.cpp sha256.cpp valve_events.cpp
          stage.cpp table.cpp vtk_io.cpp xdmf.cpp compare/compare.cpp ${version_cpp}
  LIBS MPI::MPI_CXX pulmo_hdf5 fmt::fmt nlohmann_json::nlohmann_json CLI11::CLI11 ${VTK_LIBRARIES})
add_dependencies(pulmo_pipeline pulmo_version)

# The valve's geometry (pipeline/valve/README.md): the surface as valve.vtp holds it, its
# narrow-band signed distance with the free-edge rule, the smeared delta, normals and
# curvature. The solver's resistive band and pulmo-post's band probe both use it, so the
# two wings measure one band.
pulmo_add_library(NAME pulmo_valve_geometry
  SOURCES valve/triangle_bvh.cpp valve/surface_curvature.cpp valve/valve_level_set.cpp valve/valve_surface_io.cpp
  LIBS pulmo_pipeline Eigen3::Eigen ${VTK_LIBRARIES})

add_executable(pulmo-compare compare/main.cpp)
target_link_libraries(pulmo-compare PRIVATE pulmo_pipeline)
pulmo_set_warnings(pulmo-compare)

# The valve events of c(t) series in a CSV, for scripts (the detector pulmo-fsi uses).
add_executable(pulmo-valve-events valve_events_main.cpp)
target_link_libraries(pulmo-valve-events PRIVATE pulmo_pipeline)
pulmo_set_warnings(pulmo-valve-events)

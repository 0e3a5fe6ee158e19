# pulmo-circulation: the closed-loop 0D circulation (thesis 2.6, 4.2) and the boundary
# pressures bc.csv of the 3D solver. The numerics live in the library pulmo_circulation,
# which the tests call directly; main.cpp is the thin stage.

# The calibrated preset is compiled in: editing the .prm re-runs CMake.
set(thesis_prm ${CMAKE_SOURCE_DIR}/data/circulation/pulmo-thesis.prm)
set(PULMO_THESIS_PRM "")
if(EXISTS ${thesis_prm})
  file(READ ${thesis_prm} PULMO_THESIS_PRM)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${thesis_prm})
endif()
configure_file(thesis_preset.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/thesis_preset.cpp @ONLY)

pulmo_add_library(NAME pulmo_circulation
  SOURCES model.cpp simulate.cpp parameters.cpp analysis.cpp outputs.cpp calibrate.cpp
          sweep.cpp coupling.cpp ${CMAKE_CURRENT_BINARY_DIR}/thesis_preset.cpp
  LIBS pulmo_pipeline)
pulmo_add_stage(NAME pulmo-circulation SOURCES main.cpp LIBS pulmo_circulation)

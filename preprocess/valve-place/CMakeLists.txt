# pulmo-valve-place (thesis 3.2.2) and the library it shares with pulmo-valve-open:
# registration (circle fit, Kabsch, ICP), surface tools (graph, Jacobi smoothing, lumen
# distance, ring sections), the valve template and the placement itself.
pulmo_add_library(NAME pulmo_valve
  SOURCES registration.cpp surface_tools.cpp valve_template.cpp placement.cpp opening.cpp valve_checks.cpp
  LIBS pulmo_pipeline Eigen3::Eigen ${VTK_LIBRARIES})
pulmo_add_stage(NAME pulmo-valve-place SOURCES main.cpp LIBS pulmo_valve)

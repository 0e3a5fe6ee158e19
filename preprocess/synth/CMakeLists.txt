# pulmo-synth: synthetic patients (artery + landmarks + truth) and the valve template.
pulmo_add_library(NAME pulmo_synth
  SOURCES artery.cpp artery_tree.cpp valve_template.cpp mesh_checks.cpp simplify.cpp synth_parameters.cpp
  LIBS pulmo_pipeline Eigen3::Eigen CGAL::CGAL ${VTK_LIBRARIES})
pulmo_add_stage(NAME pulmo-synth SOURCES main.cpp LIBS pulmo_synth)

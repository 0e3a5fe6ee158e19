# pulmo-post: postprocessing of a pulmo-fsi run folder (thesis 4.3-4.5).
pulmo_add_library(NAME pulmo_post
  SOURCES run_folder.cpp kinematics.cpp boundary.cpp probes.cpp landmarks.cpp plots.cpp render.cpp report.cpp valve_band.cpp
          postprocess.cpp
  LIBS pulmo_pipeline pulmo_valve_geometry Eigen3::Eigen ${VTK_LIBRARIES})
pulmo_add_stage(NAME pulmo-post SOURCES main.cpp LIBS pulmo_post)

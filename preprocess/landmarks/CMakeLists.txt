# pulmo-landmarks (issue 20): the valve landmarks found automatically on a capped artery.
# The library holds the sections, the CGAL skeleton, the search and the picture, so that the
# unit tests call them directly.
pulmo_add_library(NAME pulmo_landmarks
  SOURCES sections.cpp centreline.cpp landmarks.cpp render.cpp
  LIBS pulmo_pipeline CGAL::CGAL Eigen3::Eigen ${VTK_LIBRARIES})
target_compile_definitions(pulmo_landmarks PUBLIC CGAL_EIGEN3_ENABLED)
pulmo_add_stage(NAME pulmo-landmarks SOURCES main.cpp LIBS pulmo_landmarks CLI11::CLI11)

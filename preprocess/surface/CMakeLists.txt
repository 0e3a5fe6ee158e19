# pulmo-surface: capping, tagging and remeshing of a segmented surface (thesis 3.1).
pulmo_add_library(NAME pulmo_surface
  SOURCES trimesh.cpp repair.cpp self_intersections.cpp clip.cpp ends.cpp sizing.cpp radius.cpp remesh.cpp
          quality.cpp surface.cpp
  LIBS pulmo_pipeline CGAL::CGAL Eigen3::Eigen pulmo_muparser ${VTK_LIBRARIES})
pulmo_add_stage(NAME pulmo-surface SOURCES main.cpp LIBS pulmo_surface CLI11::CLI11)

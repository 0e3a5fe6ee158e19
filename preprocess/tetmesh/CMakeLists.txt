# pulmo-tetmesh: TetGen tetrahedra inside a capped, tagged surface (thesis 3.1).
pulmo_add_library(NAME pulmo_tetmesh
  SOURCES parameters.cpp surface_checks.cpp tetgen_run.cpp
  LIBS pulmo_pipeline pulmo_tetgen CGAL::CGAL ${VTK_LIBRARIES})
pulmo_add_stage(NAME pulmo-tetmesh SOURCES main.cpp LIBS pulmo_tetmesh)

# pulmo-tet2hex: each tetrahedron into four hexahedra, each boundary triangle into three
# quadrilaterals (thesis 3.1, vmtkmesh2hex).
pulmo_add_library(NAME pulmo_tet2hex
  SOURCES split.cpp statistics.cpp
  LIBS pulmo_pipeline ${VTK_LIBRARIES})
pulmo_add_stage(NAME pulmo-tet2hex SOURCES main.cpp LIBS pulmo_tet2hex)

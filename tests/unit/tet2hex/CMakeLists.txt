# pulmo-tet2hex: the split (volumes, areas, point sharing, Jacobians), its statistics and
# the Gmsh export. The tetrahedral inputs come from pulmo-tetmesh's library, so these
# tests need that area too (PULMO_AREAS="tetmesh;tet2hex").
if(TARGET pulmo_tetmesh)
  pulmo_add_test(NAME unit.tet2hex SOURCES test_tet2hex.cpp LIBS pulmo_tet2hex pulmo_tetmesh
    LABELS unit TIMEOUT 300)
else()
  message(STATUS "unit.tet2hex needs the tetmesh area: not built")
endif()

# pulmo-fsi: the 3D fluid solver with the resistive immersed valve.
# valve/ (valve geometry and the valve ODE, no PETSc inside) is its own library.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/valve/CMakeLists.txt)
  add_subdirectory(valve)
endif()

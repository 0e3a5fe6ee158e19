# The tree case's outlets (pipeline/stages.mk, solver/fsi/README.md 'Outlet resistances'):
# Murray resistances R_k ~ A_k^(-3/2) that in parallel make the circulation's R_AR,PUL, at
# the distal pressure p_VEN,PUL, so that the distal vascular bed, not the 3D branches
# alone, sets the split over its 16 outlets.
OUTLETS := resistance

# pulmo-fsi across rank counts and restarts: the test drives `mpirun -np N pulmo-fsi`.
pulmo_add_test(NAME mpi.fsi.equivalence SOURCES mpi_equivalence_test.cpp LIBS pulmo_fsi_testsupport
               LABELS "mpi" TIMEOUT 1200)
target_compile_definitions(mpi.fsi.equivalence PRIVATE PULMO_MPIRUN="${MPIEXEC_PROGRAM}")

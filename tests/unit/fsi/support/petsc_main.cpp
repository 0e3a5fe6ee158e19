// GoogleTest main for pulmo-fsi's tests: PETSc (and MPI) around the whole test run.
#include <gtest/gtest.h>
#include <petscsys.h>

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  if (PetscInitializeNoArguments()) return 2;
  const int result = RUN_ALL_TESTS();
  PetscFinalize();
  return result;
}

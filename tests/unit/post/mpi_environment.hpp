// MPI for a gtest executable of the post tests: initialised once (unless someone did),
// finalised at the end. Register it in one file with
//   ::testing::AddGlobalTestEnvironment(new pulmo::post::testing::MpiEnvironment)
#pragma once
#include <gtest/gtest.h>
#include <mpi.h>

namespace pulmo::post::testing {

struct MpiEnvironment : ::testing::Environment {
  void SetUp() override {
    int ok = 0;
    MPI_Initialized(&ok);
    if (!ok) MPI_Init(nullptr, nullptr);
  }
  void TearDown() override { MPI_Finalize(); }
};

}  // namespace pulmo::post::testing

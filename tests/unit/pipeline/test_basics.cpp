#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "pipeline/atomic_file.hpp"
#include "pipeline/errors.hpp"
#include "pipeline/log.hpp"
#include "pipeline/sha256.hpp"
#include "pipeline/table.hpp"
#include "pipeline/schemas.hpp"

namespace fs = std::filesystem;

namespace {
fs::path scratch(const std::string& name) {
  fs::path p = fs::temp_directory_path() / ("pulmo-unit-" + name);
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}
}  // namespace

TEST(Sha256, KnownVectors) {
  EXPECT_EQ(pulmo::sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(pulmo::sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(pulmo::sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(pulmo::sha256_hex(std::string(1000000, 'a')),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST(AtomicFile, NothingUnderTheFinalNameUntilCommit) {
  const fs::path dir = scratch("atomic");
  const std::string final_path = (dir / "out.txt").string();
  {
    pulmo::AtomicFile f(final_path);
    std::ofstream(f.temp_path()) << "partial";
    EXPECT_FALSE(fs::exists(final_path));
  }  // destroyed without commit: as if the stage failed
  EXPECT_FALSE(fs::exists(final_path));
  EXPECT_TRUE(fs::is_empty(dir));
  pulmo::write_text_file(final_path, "complete");
  EXPECT_EQ(pulmo::read_text_file(final_path), "complete");
}

TEST(AtomicFile, OutputSetCommitsTogether) {
  const fs::path dir = scratch("outset");
  {
    pulmo::OutputSet set;
    std::ofstream(set.add((dir / "a").string())) << "a";
    std::ofstream(set.add((dir / "b").string())) << "b";
    // no commit_all: a failure between writes
  }
  EXPECT_TRUE(fs::is_empty(dir));
  EXPECT_THROW(pulmo::AtomicFile((dir / "missing/x").string()), pulmo::InputError);
}

TEST(Table, RoundTripAndInterpolation) {
  const fs::path dir = scratch("table");
  pulmo::Table t({"t", "p_in"});
  t.add_row({0.0, 100.0});
  t.add_row({0.1, 200.0});
  t.add_row({0.3, 0.0});
  const std::string path = (dir / "bc.csv").string();
  pulmo::write_csv(t, path);
  const pulmo::Table r = pulmo::read_csv(path);
  EXPECT_EQ(r.rows(), 3u);
  EXPECT_DOUBLE_EQ(pulmo::interpolate(r, "p_in", 0.05), 150.0);
  EXPECT_DOUBLE_EQ(pulmo::interpolate(r, "p_in", 0.2), 100.0);
  EXPECT_THROW(pulmo::interpolate(r, "p_in", 0.31), pulmo::InputError);
  EXPECT_THROW(r.column("p_out"), pulmo::InputError);
  pulmo::schema::check_bc_table(r);
}

TEST(Table, BadCsvIsAnInputErrorWithTheLine) {
  const fs::path dir = scratch("badcsv");
  const std::string path = (dir / "bc.csv").string();
  std::ofstream(path) << "t,p_in\n0,1\n0.1,nan\n";
  try {
    pulmo::read_csv(path);
    FAIL() << "NaN accepted";
  } catch (const pulmo::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bc.csv:3"), std::string::npos) << e.what();
  }
  std::ofstream(path) << "t,p_in\n0.2,1\n0.1,2\n";
  EXPECT_THROW(pulmo::schema::check_bc_table(pulmo::read_csv(path)), pulmo::InputError);
  std::ofstream(path) << "t,p_in\n0.2,1,3\n";
  EXPECT_THROW(pulmo::read_csv(path), pulmo::InputError);
}

TEST(Progress, LineShowsPercentRateAndEta) {
  const std::string l = pulmo::log::Progress::line("stepping", 25, 100, 5.0);
  EXPECT_NE(l.find(" 25%"), std::string::npos) << l;
  EXPECT_NE(l.find("5/s"), std::string::npos) << l;
  EXPECT_NE(l.find("ETA 15 s"), std::string::npos) << l;
}

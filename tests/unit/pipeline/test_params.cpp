#include <gtest/gtest.h>

#include <fstream>

#include "pipeline/errors.hpp"
#include "pipeline/params.hpp"

using pulmo::InputError;
using pulmo::Parameters;

namespace {
Parameters example() {
  Parameters p;
  p.real("time/dt", 1e-4, "s", "time step", 1e-8, 1.0)
      .integer("time/beats", 10, "number of beats", 1, 1000)
      .boolean("output/plots", true, "write PNG plots")
      .selection("valve/mode", "full-fsi", {"full-fsi", "prescribed", "on-off"}, "valve motion")
      .real_list("valve/centre", "0, 0, 0.01", "m", "valve centre")
      .text("case/name", "patient-a", "case name");
  return p;
}

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(Parameters, DefaultsAndTypedAccess) {
  const Parameters p = example();
  EXPECT_DOUBLE_EQ(p.get_real("time/dt"), 1e-4);
  EXPECT_EQ(p.get_int("time/beats"), 10);
  EXPECT_TRUE(p.get_bool("output/plots"));
  EXPECT_EQ(p.get_text("valve/mode"), "full-fsi");
  const auto c = p.get_point("valve/centre");
  EXPECT_DOUBLE_EQ(c[2], 0.01);
  EXPECT_FALSE(p.was_set("time/dt"));
}

TEST(Parameters, ReadsPrmSyntaxWithNestedSubsectionsAndComments) {
  Parameters p = example();
  p.read_string("# header\nsubsection time\n  set dt = 5e-5   # halved\n  set beats=3\nend\n"
                "subsection valve\n set mode = on-off\nend\n",
                "test.prm");
  EXPECT_DOUBLE_EQ(p.get_real("time/dt"), 5e-5);
  EXPECT_EQ(p.get_int("time/beats"), 3);
  EXPECT_EQ(p.get_text("valve/mode"), "on-off");
  EXPECT_TRUE(p.was_set("time/dt"));
}

TEST(Parameters, UnknownKeyNamesFileLineAndClosestKey) {
  Parameters p = example();
  const std::string m = message_of([&] { p.read_string("subsection time\n  set dtt = 1\nend\n", "case.prm"); });
  EXPECT_NE(m.find("case.prm:2"), std::string::npos) << m;
  EXPECT_NE(m.find("time/dtt"), std::string::npos) << m;
  EXPECT_NE(m.find("did you mean 'time/dt'"), std::string::npos) << m;
}

TEST(Parameters, WrongTypeAndOutOfRangeAreErrors) {
  Parameters p = example();
  EXPECT_NE(message_of([&] { p.set_assignment("time/beats=2.5"); }).find("integer"), std::string::npos);
  EXPECT_NE(message_of([&] { p.set_assignment("time/dt=abc"); }).find("real number"), std::string::npos);
  const std::string range = message_of([&] { p.set_assignment("time/dt=2"); });
  EXPECT_NE(range.find("out of range"), std::string::npos) << range;
  const std::string choice = message_of([&] { p.set_assignment("valve/mode=prescribd"); });
  EXPECT_NE(choice.find("did you mean 'prescribed'"), std::string::npos) << choice;
  EXPECT_NE(message_of([&] { p.set_assignment("output/plots=maybe"); }).find("boolean"), std::string::npos);
  EXPECT_NE(message_of([&] { p.set_assignment("valve/centre=1,x,2"); }).find("'x'"), std::string::npos);
}

TEST(Parameters, SyntaxErrorsAreReported) {
  Parameters p = example();
  EXPECT_NE(message_of([&] { p.read_string("subsection time\nset dt = 1e-3\n", "a.prm"); }).find("never closed"),
            std::string::npos);
  EXPECT_NE(message_of([&] { p.read_string("end\n", "a.prm"); }).find("a.prm:1"), std::string::npos);
  EXPECT_NE(message_of([&] { p.read_string("sett x = 1\n", "a.prm"); }).find("cannot read"), std::string::npos);
  EXPECT_NE(message_of([&] { p.set_assignment("time/dt"); }).find("key=value"), std::string::npos);
}

TEST(Parameters, PrintedFileReadsBackToTheSameValues) {
  Parameters p = example();
  p.set_assignment("time/dt=2e-4");
  p.set_assignment("valve/mode=prescribed");
  const std::string text = p.to_prm("round trip");
  Parameters q = example();
  q.read_string(text, "printed.prm");
  for (const auto& d : p.declarations()) {
    if (d.kind == pulmo::ParamKind::real) {
      EXPECT_DOUBLE_EQ(q.get_real(d.path), p.get_real(d.path));
    }
  }
  EXPECT_EQ(q.get_text("valve/mode"), "prescribed");
  EXPECT_NE(text.find("# time step [s], range [1e-08, 1]"), std::string::npos) << text;
  EXPECT_NE(p.to_prm("defaults", true).find("set dt = 0.0001"), std::string::npos);
}

TEST(Parameters, UndeclaredReadIsAnInternalError) {
  const Parameters p = example();
  EXPECT_THROW(p.get_real("time/nothing"), pulmo::InternalError);
  EXPECT_THROW(p.get_int("time/dt"), pulmo::InternalError);
}

TEST(Parameters, EditDistance) {
  EXPECT_EQ(pulmo::edit_distance("kitten", "sitting"), 3u);
  EXPECT_EQ(pulmo::edit_distance("", "abc"), 3u);
  EXPECT_EQ(pulmo::edit_distance("same", "same"), 0u);
}

TEST(Parameters, ChangesFromDefaultsListOnlyRealChanges) {
  Parameters p = example();
  p.read_string("subsection time\n  set dt = 0.0001\n  set beats = 12\nend\n"
                "subsection valve\n  set centre = 0, 0.0, 1e-2\n  set mode = on-off\nend\n",
                "case.prm");
  p.set_assignment("output/plots=false");
  const auto changes = p.changes_from_defaults();
  // dt = 0.0001 and centre = 0, 0.0, 1e-2 equal their defaults as numbers: not changes.
  ASSERT_EQ(changes.size(), 3u);
  EXPECT_EQ(changes[0].path, "time/beats");
  EXPECT_EQ(changes[0].value, "12");
  EXPECT_EQ(changes[0].default_value, "10");
  EXPECT_EQ(changes[0].from, "case.prm:3");
  EXPECT_EQ(changes[1].path, "output/plots");
  EXPECT_EQ(changes[1].from, "--set");
  EXPECT_EQ(changes[2].path, "valve/mode");
  EXPECT_EQ(changes[2].value, "on-off");
}

TEST(Parameters, PrmEntriesHonourSubsectionsWithoutDeclarations) {
  const std::string file = ::testing::TempDir() + "/entries.prm";
  {
    std::ofstream out(file);
    out << "subsection valve\n  set half thickness = 0.003  # eps\nend\n"
           "subsection output\n  set half thickness = 7\nend\n"
           "subsection valve\n  set half thickness = 0.002\nend\n";
  }
  const auto entries = pulmo::read_prm_entries(file);
  EXPECT_EQ(entries.at("valve/half thickness").value, "0.002");  // the later assignment wins
  EXPECT_EQ(entries.at("valve/half thickness").where, file + ":8");
  EXPECT_EQ(entries.at("output/half thickness").value, "7");
  EXPECT_EQ(entries.count("half thickness"), 0u);
  EXPECT_THROW(pulmo::read_prm_entries(file + ".missing"), InputError);
}

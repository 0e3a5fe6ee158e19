// Presets exactly as published, how --preset / --prm / --set combine, and the bad
// parameters the issue names, each an InputError with a clear sentence.
#include <gtest/gtest.h>

#include <string>

#include "pipeline/errors.hpp"
#include "solver/circulation/parameters.hpp"

using namespace pulmo;
using namespace pulmo::circulation;
namespace pc = pulmo::circulation;  // gtest has its own Setup

namespace {

Parameters declared(const std::string& preset_name = "regazzoni2020") {
  Parameters p;
  declare_parameters(p, preset(preset_name));
  return p;
}

// The message of the InputError that reading `assignments` raises ("" if none).
std::string error_for(const std::vector<std::string>& assignments) {
  Parameters p = declared();
  try {
    for (const auto& a : assignments) p.set_assignment(a);
    setup_from_parameters(p);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(CirculationParameters, Regazzoni2020AsPublished) {
  const pc::Setup s = preset("regazzoni2020");
  EXPECT_EQ(s.model.period, 0.8);
  const Chamber& la = s.model.chambers[LA];
  EXPECT_EQ(la.EA, 0.07); EXPECT_EQ(la.EB, 0.09); EXPECT_EQ(la.V0, 4);
  EXPECT_EQ(la.tC, 0.80); EXPECT_EQ(la.TC, 0.17); EXPECT_EQ(la.TR, 0.17);
  const Chamber& lv = s.model.chambers[LV];
  EXPECT_EQ(lv.EA, 2.75); EXPECT_EQ(lv.EB, 0.08); EXPECT_EQ(lv.V0, 5);
  EXPECT_EQ(lv.tC, 0.0); EXPECT_EQ(lv.TC, 0.34); EXPECT_EQ(lv.TR, 0.17);
  const Chamber& ra = s.model.chambers[RA];
  EXPECT_EQ(ra.EA, 0.06); EXPECT_EQ(ra.EB, 0.07); EXPECT_EQ(ra.V0, 4);
  const Chamber& rv = s.model.chambers[RV];
  EXPECT_EQ(rv.EA, 0.55); EXPECT_EQ(rv.EB, 0.05); EXPECT_EQ(rv.V0, 10);
  EXPECT_EQ(rv.TC, 0.34); EXPECT_EQ(rv.TR, 0.17);
  for (const auto& v : s.model.valves) {
    EXPECT_EQ(v.Rmin, 0.0075);
    EXPECT_EQ(v.Rmax, 75006.2);
  }
  EXPECT_EQ(s.model.systemic.R_AR, 0.8); EXPECT_EQ(s.model.systemic.C_AR, 1.2);
  EXPECT_EQ(s.model.systemic.R_VEN, 0.26); EXPECT_EQ(s.model.systemic.C_VEN, 60);
  EXPECT_EQ(s.model.systemic.L_AR, 5e-3); EXPECT_EQ(s.model.systemic.L_VEN, 5e-4);
  EXPECT_EQ(s.model.pulmonary.R_AR, 0.1625); EXPECT_EQ(s.model.pulmonary.C_AR, 10);
  EXPECT_EQ(s.model.pulmonary.R_VEN, 0.1625); EXPECT_EQ(s.model.pulmonary.C_VEN, 16);
  EXPECT_EQ(s.model.pulmonary.L_AR, 5e-4); EXPECT_EQ(s.model.pulmonary.L_VEN, 5e-4);
  const State expected = {65, 120, 65, 145, 80, 30, 35, 24, 0, 0, 0, 0};
  EXPECT_EQ(s.initial, expected);
}

TEST(CirculationParameters, BaselineAsPublished) {
  const pc::Setup s = preset("baseline");
  const Chamber& la = s.model.chambers[LA];
  EXPECT_EQ(la.EB, 0.18); EXPECT_EQ(la.tC, 0.90);
  const Chamber& lv = s.model.chambers[LV];
  EXPECT_EQ(lv.EA, 3.35); EXPECT_EQ(lv.EB, 0.20); EXPECT_EQ(lv.V0, 42);
  EXPECT_EQ(lv.tC, 0.10); EXPECT_EQ(lv.TC, 0.25); EXPECT_EQ(lv.TR, 0.40);
  const Chamber& rv = s.model.chambers[RV];
  EXPECT_EQ(rv.EA, 0.55); EXPECT_EQ(rv.EB, 0.05); EXPECT_EQ(rv.V0, 16);
  EXPECT_EQ(rv.tC, 0.10); EXPECT_EQ(rv.TC, 0.25); EXPECT_EQ(rv.TR, 0.40);
  EXPECT_EQ(s.model.chambers[RA].tC, 0.90);
  EXPECT_EQ(s.model.systemic.R_AR, 0.84); EXPECT_EQ(s.model.systemic.R_VEN, 0.32);
  EXPECT_EQ(s.model.pulmonary.R_AR, 0.032); EXPECT_EQ(s.model.pulmonary.R_VEN, 0.035);
  const State expected = {80, 110, 80, 110, 70, 40, 25, 20, 0, 0, 0, 0};
  EXPECT_EQ(s.initial, expected);
}

TEST(CirculationParameters, PresetSetsDefaultsPrmAndSetOverride) {
  Parameters p = declared("baseline");
  EXPECT_EQ(p.get_real("chambers/LV/V0"), 42);  // the preset's default
  p.read_string("subsection chambers\n subsection RV\n  set EA = 0.7\n end\nend\n", "test.prm");
  p.set_assignment("valves/pulmonary/Rmin=0.005");
  const pc::Setup s = setup_from_parameters(p);
  EXPECT_EQ(s.model.chambers[RV].EA, 0.7);
  EXPECT_EQ(s.model.valves[PV].Rmin, 0.005);
  EXPECT_EQ(s.model.valves[AV].Rmin, 0.0075);
  EXPECT_EQ(s.model.chambers[LV].V0, 42);  // untouched keys keep the preset's value
  // A round trip through the .prm the stage writes gives the same set.
  Parameters q = declared("regazzoni2020");
  q.read_string(p.to_prm("round trip"), "written.prm");
  EXPECT_EQ(setup_from_parameters(q).model.chambers[LV].V0, 42);
  EXPECT_EQ(setup_from_parameters(q).model.chambers[RV].EA, 0.7);
}

TEST(CirculationParameters, UnknownPresetNamesTheChoices) {
  try {
    preset("regazoni");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("regazzoni2020, baseline, pulmo-thesis"), std::string::npos);
  }
}

TEST(CirculationParameters, PresetFromCommandLine) {
  const char* a1[] = {"x", "--preset", "baseline", "-o", "d"};
  EXPECT_EQ(preset_from_command_line(5, const_cast<char**>(a1)), "baseline");
  const char* a2[] = {"x", "--preset=pulmo-thesis"};
  EXPECT_EQ(preset_from_command_line(2, const_cast<char**>(a2)), "pulmo-thesis");
  const char* a3[] = {"x", "-o", "d"};
  EXPECT_EQ(preset_from_command_line(3, const_cast<char**>(a3)), "regazzoni2020");
}

TEST(CirculationParameters, BadParametersAreClearInputErrors) {
  const auto has = [](const std::string& message, const std::string& part) {
    return message.find(part) != std::string::npos;
  };
  std::string m = error_for({"valves/pulmonary/Rmin=1e6"});
  EXPECT_TRUE(has(m, "valves/pulmonary/Rmin = 1000000 is above valves/pulmonary/Rmax")) << m;
  m = error_for({"circuits/systemic/C_AR=0"});
  EXPECT_TRUE(has(m, "circuits/systemic/C_AR = 0") && has(m, "compliance must be positive")) << m;
  m = error_for({"circuits/pulmonary/C_VEN=-2"});
  EXPECT_TRUE(has(m, "circuits/pulmonary/C_VEN = -2") && has(m, "compliance")) << m;
  m = error_for({"chambers/LV/EB=0"});
  EXPECT_TRUE(has(m, "chambers/LV/EB = 0") && has(m, "elastance")) << m;
  m = error_for({"chambers/RA/EA=-0.1"});
  EXPECT_TRUE(has(m, "chambers/RA/EA = -0.1") && has(m, "elastance")) << m;
  m = error_for({"time/period=0"});
  EXPECT_TRUE(has(m, "time/period = 0") && has(m, "period must be positive")) << m;
  m = error_for({"time/period=-0.8"});
  EXPECT_TRUE(has(m, "time/period = -0.8")) << m;
  m = error_for({"chambers/RV/TC=0.7", "chambers/RV/TR=0.4"});
  EXPECT_TRUE(has(m, "longer than the period") && has(m, "chambers/RV/TC")) << m;
  m = error_for({"time/dt=3e-4"});
  EXPECT_TRUE(has(m, "does not divide the period")) << m;
  m = error_for({"circuits/systemic/R_AR=0"});
  EXPECT_TRUE(has(m, "resistance must be positive")) << m;
  m = error_for({"circuits/pulmonary/L_AR=0"});
  EXPECT_TRUE(has(m, "inductance must be positive")) << m;
  EXPECT_EQ(error_for({"valves/pulmonary/Rmin=0"}), "");  // allowed: raised to the floor
  EXPECT_EQ(error_for({}), "");
}

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "engine/error.h"
#include "engine/parameters.h"

namespace eddy {
namespace {

ParameterSet sample() {
  ParameterSet p;
  p.declareReal("time.dt", 0.01, 1e-5, 0.1, "s", "Time step.");
  p.declareInt("grid.padding", 4, 0, 64, "cells", "Padding.");
  p.declareBool("vorticity.stretching", true, "Stretching.");
  p.declareChoice("velocity.solver", "direct", {"direct", "treecode"}, "Solver.");
  p.declareVec3("fluid.gravity", glm::vec3(0, -9.81f, 0), -100, 100, "m/s^2", "Gravity.");
  return p;
}

std::string errorOf(auto&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Parameters, DeclarationsCarryGroupRangeUnitAndDefault) {
  ParameterSet p = sample();
  const auto& s = p.spec("time.dt");
  EXPECT_EQ(s.group, "time");
  EXPECT_EQ(s.unit, "s");
  EXPECT_DOUBLE_EQ(s.minimum, 1e-5);
  EXPECT_DOUBLE_EQ(p.real("time.dt"), 0.01);
  EXPECT_EQ(p.integer("grid.padding"), 4);
  EXPECT_TRUE(p.flag("vorticity.stretching"));
  EXPECT_EQ(p.choice("velocity.solver"), "direct");
  EXPECT_FLOAT_EQ(p.vec3("fluid.gravity").y, -9.81f);
  EXPECT_EQ(p.specs().size(), 5u);
  EXPECT_FALSE(p.isSet("time.dt"));
}

TEST(Parameters, AssignParsesEachType) {
  ParameterSet p = sample();
  p.assign("time.dt=0.005");
  p.assign("grid.padding=7");
  p.assign("vorticity.stretching=false");
  p.assign("velocity.solver=treecode");
  p.assign("fluid.gravity=[0,0,-1]");
  EXPECT_DOUBLE_EQ(p.real("time.dt"), 0.005);
  EXPECT_EQ(p.integer("grid.padding"), 7);
  EXPECT_FALSE(p.flag("vorticity.stretching"));
  EXPECT_EQ(p.choice("velocity.solver"), "treecode");
  EXPECT_FLOAT_EQ(p.vec3("fluid.gravity").z, -1.0f);
  EXPECT_TRUE(p.isSet("time.dt"));
  p.resetToDefaults();
  EXPECT_DOUBLE_EQ(p.real("time.dt"), 0.01);
}

TEST(Parameters, OutOfRangeErrorsNameTheFieldAndTheRange) {
  ParameterSet p = sample();
  const std::string e = errorOf([&] { p.assign("time.dt=5"); });
  EXPECT_NE(e.find("time.dt"), std::string::npos) << e;
  EXPECT_NE(e.find("[1e-05, 0.1] s"), std::string::npos) << e;
  EXPECT_NE(errorOf([&] { p.assign("grid.padding=2.5"); }).find("not an integer"), std::string::npos);
  EXPECT_NE(errorOf([&] { p.assign("velocity.solver=magic"); }).find("direct, treecode"), std::string::npos);
  EXPECT_NE(errorOf([&] { p.assign("fluid.gravity=[0,0,1000]"); }).find("component 2"), std::string::npos);
  EXPECT_NE(errorOf([&] { p.assign("time.dtt=1"); }).find("unknown parameter"), std::string::npos);
  EXPECT_NE(errorOf([&] { p.assign("nonsense"); }).find("key=value"), std::string::npos);
  EXPECT_NE(errorOf([&] { p.assign("time.dt=\"fast\""); }).find("expected a number"), std::string::npos);
  EXPECT_DOUBLE_EQ(p.real("time.dt"), 0.01);  // a rejected value leaves the old one
}

TEST(Parameters, SetAllNamesTheFileAndFieldPath) {
  ParameterSet p = sample();
  const auto j = nlohmann::json::parse(R"({"time.dt": 1.0})");
  const std::string e = errorOf([&] { p.setAll(j, "scene.json", "parameters"); });
  EXPECT_NE(e.find("scene.json"), std::string::npos) << e;
  EXPECT_NE(e.find("parameters.time.dt"), std::string::npos) << e;
  EXPECT_NE(e.find("out of range"), std::string::npos) << e;
  const auto unknown = nlohmann::json::parse(R"({"time.step": 1.0})");
  EXPECT_NE(errorOf([&] { p.setAll(unknown, "scene.json", "parameters"); }).find("parameters.time.step"),
            std::string::npos);
}

TEST(Parameters, SetDefaultKeepsUserValues) {
  ParameterSet p = sample();
  p.setDefault("time.dt", 0.02);
  EXPECT_DOUBLE_EQ(p.real("time.dt"), 0.02);
  p.assign("time.dt=0.03");
  p.setDefault("time.dt", 0.04);
  EXPECT_DOUBLE_EQ(p.real("time.dt"), 0.03);
  EXPECT_DOUBLE_EQ(p.toJson()["time.dt"].get<double>(), 0.03);
}

TEST(Parameters, BadDeclarationsAreProgrammingErrors) {
  ParameterSet p = sample();
  EXPECT_THROW(p.declareReal("time.dt", 1, 0, 2, "", ""), std::logic_error);
  EXPECT_THROW(p.declareReal("x.y", 5, 0, 2, "", ""), std::logic_error);
  EXPECT_THROW(p.real("velocity.solver"), std::logic_error);
}

}  // namespace
}  // namespace eddy

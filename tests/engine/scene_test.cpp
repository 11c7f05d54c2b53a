#include <gtest/gtest.h>

#include "engine/error.h"
#include "engine/scene.h"

namespace eddy {
namespace {

std::string errorOf(const std::string& text) {
  try {
    parseScene(text, "bad.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Scene, ParsesTopLevelObjects) {
  const SceneFile s = parseScene(R"({"version": 1, "name": "x", "parameters": {"time.dt": 0.1},
                                     "emitters": [{"type": "density_ball"}], "camera": {"fov_y": 30}})",
                                 "a.json");
  EXPECT_EQ(s.name, "x");
  EXPECT_EQ(s.emitters.size(), 1u);
  EXPECT_DOUBLE_EQ(s.parameters["time.dt"].get<double>(), 0.1);
  const Camera c = readCamera(s.camera, s.path);
  EXPECT_FLOAT_EQ(c.fovYDegrees, 30.0f);
}

TEST(Scene, MalformedJsonNamesFileLineAndColumn) {
  const std::string e = errorOf("{\n  \"version\": 1,\n  \"name\": \n}");
  EXPECT_NE(e.find("bad.json"), std::string::npos) << e;
  EXPECT_NE(e.find("line 4"), std::string::npos) << e;
}

TEST(Scene, UnknownTopLevelFieldIsNamed) {
  const std::string e = errorOf(R"({"version": 1, "emiters": []})");
  EXPECT_NE(e.find("'emiters'"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown field"), std::string::npos) << e;
}

TEST(Scene, WrongVersionAndWrongTypesAreNamed) {
  EXPECT_NE(errorOf(R"({"version": 7})").find("'version'"), std::string::npos);
  EXPECT_NE(errorOf(R"({"emitters": {}})").find("'emitters'"), std::string::npos);
  EXPECT_NE(errorOf(R"([1, 2])").find("expected a JSON object"), std::string::npos);
}

TEST(Scene, MissingFileIsAnInputError) {
  EXPECT_THROW(loadSceneFile("/nonexistent/scene.json"), InputError);
}

TEST(Scene, FieldReaderChecksRangesTypesAndUnknownKeys) {
  const auto j = nlohmann::json::parse(R"({"radius": -1, "center": [0, 0], "extra": 1, "name": 3})");
  FieldReader r(j, "f.json", "emitters[0]");
  try {
    r.number("radius", 0.0, 10.0, std::nullopt, "m");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("emitters[0].radius"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("[0, 10] m"), std::string::npos);
  }
  EXPECT_THROW(r.vec3("center", -1, 1), InputError);
  EXPECT_THROW(r.text("name", {}), InputError);
  EXPECT_THROW(r.number("missing", 0, 1), InputError);
  EXPECT_DOUBLE_EQ(r.number("optional", 0, 1, 0.5), 0.5);
  try {
    r.finish();
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("emitters[0].extra"), std::string::npos) << e.what();
  }
}

TEST(Scene, CameraValidation) {
  EXPECT_THROW(readCamera(nlohmann::json::parse(R"({"eye": [0,0,0], "target": [0,0,0]})"), "c.json"),
               InputError);
  EXPECT_THROW(readCamera(nlohmann::json::parse(R"({"fov_y": 500})"), "c.json"), InputError);
}

}  // namespace
}  // namespace eddy

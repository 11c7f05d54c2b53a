// Hostile input to the engine's readers: deep nesting, overflowing numbers, huge values and malformed
// .npy headers are InputErrors naming the file and field, never crashes, internal errors or big allocations.
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "engine/error.h"
#include "engine/json_input.h"
#include "engine/npy.h"
#include "engine/parameters.h"
#include "engine/scene.h"

namespace eddy {
namespace {

template <class F>
std::string inputErrorOf(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no InputError)";
}

std::string nested(std::size_t depth, char open, char close, const std::string& inner = "1") {
  return std::string(depth, open) + inner + std::string(depth, close);
}

TEST(InputLimits, DeeplyNestedScenesAreRefusedWhileParsing) {
  // 50,000 unclosed '[' (the error-message builder used to recurse per level).
  std::string e = inputErrorOf([] { parseScene(std::string(50000, '['), "deep.json"); });
  EXPECT_NE(e.find("deep.json"), std::string::npos) << e;
  EXPECT_NE(e.find("nested deeper than"), std::string::npos) << e;
  // A well-formed value a million levels deep inside camera (used to crash while the scene was copied).
  e = inputErrorOf([] {
    parseScene(R"({"version": 1, "camera": {"eye": )" + nested(1000000, '[', ']') + "}}", "cam.json");
  });
  EXPECT_NE(e.find("cam.json: field 'camera.eye[0][0]"), std::string::npos) << e.substr(0, 300);
  EXPECT_LT(e.size(), 300u);
  // Objects nest the same way.
  std::string objects;
  for (int i = 0; i < 50000; ++i) objects += "{\"a\":";
  e = inputErrorOf([&] { parseScene(objects, "objects.json"); });
  EXPECT_NE(e.find("nested deeper than"), std::string::npos) << e;
  // The bound leaves every shipped scene's depth (at most 4) far behind.
  EXPECT_NO_THROW(parseJson(nested(kMaxJsonDepth - 1, '[', ']'), "ok.json"));
  EXPECT_THROW(parseJson(nested(kMaxJsonDepth + 1, '[', ']'), "no.json"), InputError);
}

TEST(InputLimits, DeeplyNestedSetValueIsAnInputError) {
  ParameterSet p;
  p.declareReal("time.dt", 0.01, 1e-5, 1.0, "s", "");
  const std::string e = inputErrorOf([&] { p.assign("time.dt=" + nested(60000, '[', ']')); });
  EXPECT_NE(e.find("field 'time.dt[0][0]"), std::string::npos) << e.substr(0, 300);
  EXPECT_NE(e.find("nested deeper than"), std::string::npos) << e.substr(0, 300);
}

TEST(InputLimits, OverflowingNumberNamesItsField) {
  const std::string e = inputErrorOf([] {
    parseScene("{\"version\": 1,\n \"emitters\": [{\"type\": \"density_ball\", \"radius\": 1e400}]}",
               "big.json");
  });
  EXPECT_NE(e.find("big.json: field 'emitters[0].radius': 1e400"), std::string::npos) << e;
  EXPECT_NE(e.find("line 2"), std::string::npos) << e;
  ParameterSet p;
  p.declareReal("time.dt", 0.01, 1e-5, 1.0, "s", "");
  const std::string set = inputErrorOf([&] { p.assign("time.dt=-1e999"); });
  EXPECT_NE(set.find("field 'time.dt'"), std::string::npos) << set;
}

TEST(InputLimits, MessagesQuoteAtMostAnExcerptOfAValue) {
  const std::string huge(10'000'000, 'x');
  nlohmann::json scene = {{"version", 1}, {"emitters", {{{"type", huge}}}}};
  std::string e = inputErrorOf([&] {
    const SceneFile s = parseScene(scene.dump(), "s.json");
    FieldReader r(s.emitters[0], s.path, "emitters[0]");
    r.text("type", {"vortex_ring", "density_ball"});
  });
  EXPECT_NE(e.find("emitters[0].type"), std::string::npos) << e.substr(0, 300);
  EXPECT_LT(e.size(), 400u) << e.substr(0, 300);
  scene = {{"version", 1}, {"parameters", {{huge, 1}}}};
  ParameterSet p;
  p.declareReal("time.dt", 0.01, 1e-5, 1.0, "s", "");
  e = inputErrorOf([&] { p.setAll(parseScene(scene.dump(), "k.json").parameters, "k.json", "parameters"); });
  EXPECT_LT(e.size(), 400u) << e.substr(0, 300);
  EXPECT_EQ(excerpt(std::string(100, 'a')).substr(0, 80), std::string(80, 'a'));
  EXPECT_NE(excerpt(std::string(100, 'a')).find("(100 bytes)"), std::string::npos);
  // Cutting never splits a UTF-8 sequence, and invalid UTF-8 never throws.
  const std::string cut = excerpt(std::string(79, 'a') + "\xc3\xa9" + std::string(50, 'b'));
  EXPECT_EQ(cut.substr(0, 80), std::string(79, 'a') + ".");
  EXPECT_NO_THROW(excerpt(nlohmann::json(std::string("\xff\xfe"))));
}

TEST(InputLimits, BooleansAreTrueFalseZeroOrOneExactly) {
  ParameterSet p;
  p.declareBool("vorticity.stretching", true, "");
  EXPECT_THROW(p.assign("vorticity.stretching=4294967297"), InputError);
  EXPECT_THROW(p.assign("vorticity.stretching=-1"), InputError);
  EXPECT_THROW(p.assign("vorticity.stretching=18446744073709551615"), InputError);
  p.assign("vorticity.stretching=0");
  EXPECT_FALSE(p.flag("vorticity.stretching"));
  p.assign("vorticity.stretching=1");
  EXPECT_TRUE(p.flag("vorticity.stretching"));
  p.assign("vorticity.stretching=false");
  EXPECT_FALSE(p.flag("vorticity.stretching"));
}

TEST(InputLimits, ParameterOriginsAreKnown) {
  ParameterSet p;
  p.declareReal("grid.spacing", 0.02, 1e-4, 10.0, "m", "");
  p.declareInt("grid.max_points", 1 << 25, 8, std::int64_t(1) << 30, "points", "");
  p.declareInt("grid.padding", 4, 0, 256, "cells", "");
  p.setAll({{"grid.padding", 2}}, "scene.json", "parameters");
  p.assign("grid.spacing=0.0001");
  EXPECT_EQ(p.origin("grid.padding"), "scene.json");
  EXPECT_EQ(p.origin("grid.max_points"), "");
  EXPECT_EQ(p.describeValues({"grid.spacing", "grid.max_points", "grid.padding"}),
            "grid.spacing = 0.0001 m (from --set grid.spacing=0.0001), grid.max_points = 33554432 points "
            "(default), grid.padding = 2 cells (from scene.json)");
}

// .npy files built in memory.
std::string npy(const std::string& header, int major = 1, std::uint32_t declaredLength = 0) {
  std::string h = header;
  const std::size_t prefix = major == 1 ? 10 : 12;
  if (!declaredLength) {
    h.append((64 - (prefix + h.size() + 1) % 64) % 64, ' ');
    h += '\n';
  }
  const std::uint32_t len = declaredLength ? declaredLength : std::uint32_t(h.size());
  std::string f = "\x93NUMPY";
  f += char(major);
  f += '\0';
  f += char(len & 0xff);
  f += char((len >> 8) & 0xff);
  if (major != 1) {
    f += char((len >> 16) & 0xff);
    f += char(len >> 24);
  }
  return f + h;
}

std::string npyErrorOf(const std::string& bytes) {
  return inputErrorOf([&] {
    std::istringstream in(bytes);
    readNpy(in, bytes.size(), "x.npy");
  });
}

std::string shapeHeader(const std::string& shape) {
  return "{'descr': '<f4', 'fortran_order': False, 'shape': " + shape + ", }";
}

TEST(InputLimits, NpyHeaderWithAHugeShapeIsRefusedWithoutRecursion) {
  std::string shape = "(";
  for (int i = 0; i < 21000; ++i) shape += "1,";
  shape += ")";
  const std::string e = npyErrorOf(npy(shapeHeader(shape)));
  EXPECT_NE(e.find("x.npy: field 'shape': more than 32 dimensions"), std::string::npos) << e;
}

TEST(InputLimits, NpyShapeEntriesMustBeNonNegativeIntegers) {
  for (const char* shape : {"('a',4,4)", "(2^64,4)", "(1234567890123456789012345678901234567890,4)",
                            "(1.5,4,4)", "(-1,4)", "(,4)", "(4,,4)", "( ,)"}) {
    const std::string e = npyErrorOf(npy(shapeHeader(shape)) + std::string(64, '\0'));
    EXPECT_NE(e.find("x.npy: field 'shape'"), std::string::npos) << shape << ": " << e;
  }
  // NumPy's own forms still read.
  const float one = 1.0f;
  std::string ok = npy(shapeHeader("(1,)")) + std::string(reinterpret_cast<const char*>(&one), 4);
  std::istringstream in(ok);
  EXPECT_EQ(readNpy(in, ok.size(), "ok.npy").shape, std::vector<std::size_t>{1});
}

TEST(InputLimits, NpyDataMustBePresentBeforeItIsAllocated) {
  const auto t0 = std::chrono::steady_clock::now();
  // 128 bytes declaring a 4 GiB array.
  std::string e = npyErrorOf(npy(shapeHeader("(1024,1024,1024)")));
  EXPECT_NE(e.find("truncated data"), std::string::npos) << e;
  // A v2 header declaring 0xFFFFFFF0 header bytes.
  e = npyErrorOf(npy("", 2, 0xFFFFFFF0u));
  EXPECT_NE(e.find("header"), std::string::npos) << e;
  // 10^15 values: refused (the file is tiny and the budget far smaller).
  e = npyErrorOf(npy(shapeHeader("(100000,100000,100000)")));
  EXPECT_NE(e.find("x.npy"), std::string::npos) << e;
  // A product of dimensions that wraps 64 bits.
  e = npyErrorOf(npy(shapeHeader("(4294967296,4294967296,16)")));
  EXPECT_NE(e.find("too many values"), std::string::npos) << e;
  // A stream of unknown length that ends early is read in bounded chunks.
  const std::string bytes = npy(shapeHeader("(1024,1024,1024)")) + std::string(1000, '\0');
  std::istringstream in(bytes);
  EXPECT_THROW(readNpy(in, UINT64_MAX, "pipe"), InputError);
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 2.0);
}

TEST(InputLimits, NpyHeaderDictIsParsedStrictly) {
  for (const char* h : {"", "{", "{'descr': '<f4'", "{'descr' '<f4'}", "{'descr': <f4}",
                        "{'descr': '<f4', 'fortran_order': False}", "{'descr': '<f4', 'shape': (1,"}) {
    EXPECT_NE(npyErrorOf(npy(h)).find("x.npy"), std::string::npos) << h;
  }
}

}  // namespace
}  // namespace eddy

#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "engine/profiler.h"

namespace eddy {
namespace {

TEST(Profiler, StagesAccumulateWithinAFrameAndSummarize) {
  Profiler p;
  for (int f = 0; f < 3; ++f) {
    p.beginFrame();
    p.add(p.stage("velocity"), 1.0 + f);
    p.add(p.stage("velocity"), 1.0);  // a second scope of the same stage adds up
    p.add(p.stage("splat"), 0.5);
  }
  EXPECT_DOUBLE_EQ(p.currentFrame()[0], 4.0);
  const auto s = p.summary();
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[0].name, "velocity");
  EXPECT_DOUBLE_EQ(s[0].meanMs, 3.0);
  EXPECT_DOUBLE_EQ(s[0].medianMs, 3.0);
  EXPECT_DOUBLE_EQ(s[0].maxMs, 4.0);
  EXPECT_DOUBLE_EQ(s[0].totalMs, 9.0);
  EXPECT_DOUBLE_EQ(s[1].totalMs, 1.5);
  EXPECT_DOUBLE_EQ(p.currentFrameJson()["splat"].get<double>(), 0.5);
  const std::string table = p.summaryTable();
  EXPECT_NE(table.find("velocity"), std::string::npos);
  EXPECT_NE(table.find("total"), std::string::npos);
}

TEST(Profiler, ScopeMeasuresWallTime) {
  Profiler p;
  p.beginFrame();
  {
    auto s = p.scope("sleep");
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_GE(p.currentFrame()[0], 19.0);
}

}  // namespace
}  // namespace eddy

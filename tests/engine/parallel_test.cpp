#include <atomic>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "engine/parallel.h"

namespace eddy {
namespace {

TEST(Parallel, ForEachVisitsEveryIndexOnce) {
  std::vector<std::atomic<int>> hits(10007);
  parallel::forEach(0, hits.size(), [&](std::size_t i) { hits[i].fetch_add(1); });
  for (const auto& h : hits) ASSERT_EQ(h.load(), 1);
}

TEST(Parallel, ReduceIsBitwiseIdenticalForAnyThreadCount) {
  std::vector<float> v(200003);
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = std::sin(float(i)) * 1e3f + 1e-3f * float(i);
  auto sum = [&] {
    return parallel::reduce(
        std::size_t(0), v.size(), 0.0f,
        [&](std::size_t b, std::size_t e) {
          float s = 0.0f;
          for (std::size_t i = b; i < e; ++i) s += v[i];
          return s;
        },
        [](float a, float b) { return a + b; }, 1000);
  };
  parallel::setThreadCount(1);
  EXPECT_EQ(parallel::threadCount(), 1);
  const float one = sum();
  parallel::setThreadCount(2);
  EXPECT_EQ(parallel::threadCount(), 2);
  const float two = sum();
  parallel::setThreadCount(0);
  EXPECT_EQ(one, two);  // bitwise: the chunking does not depend on threads
  double exact = 0.0;
  for (float x : v) exact += x;
  EXPECT_NEAR(one, exact, 1e-3 * std::abs(exact) + 1.0);
}

TEST(Parallel, EmptyRangesAreNoOps) {
  int calls = 0;
  parallel::forEach(5, 5, [&](std::size_t) { ++calls; });
  EXPECT_EQ(calls, 0);
  EXPECT_EQ(parallel::reduce(
                std::size_t(3), std::size_t(3), 42, [](std::size_t, std::size_t) { return 1; },
                [](int a, int b) { return a + b; }),
            42);
}

}  // namespace
}  // namespace eddy

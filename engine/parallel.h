// The one place Eddy talks to TBB for loops and thread counts (a facade in the manner of Jet's parallel.h).
//
// Reductions are deterministic: the range is cut into fixed chunks that do not depend on the thread count
// and the partial results are combined in chunk order, so 1 and N threads give bitwise identical sums.
#pragma once

#include <cstddef>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace eddy::parallel {

// Sets the number of worker threads for the whole process (0 = all hardware threads). Thread-safe to call
// between frames; the setting lasts until the next call.
void setThreadCount(int threads);
// The number of threads parallel loops may use now.
int threadCount();

// f(begin, end) over sub-ranges of [begin, end) of at least `grain` items.
template <typename F>
void forRange(std::size_t begin, std::size_t end, F&& f, std::size_t grain = 1) {
  if (end <= begin) return;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(begin, end, grain),
                    [&](const tbb::blocked_range<std::size_t>& r) { f(r.begin(), r.end()); });
}

// f(i) for every i in [begin, end).
template <typename F>
void forEach(std::size_t begin, std::size_t end, F&& f, std::size_t grain = 1) {
  forRange(
      begin, end,
      [&](std::size_t b, std::size_t e) {
        for (std::size_t i = b; i < e; ++i) f(i);
      },
      grain);
}

// Deterministic reduction: partial(b, e) -> T over fixed chunks of `chunk` items, then combine(a, b) left to
// right in chunk order starting from identity.
template <typename T, typename Partial, typename Combine>
T reduce(std::size_t begin, std::size_t end, T identity, Partial&& partial, Combine&& combine,
         std::size_t chunk = 4096) {
  if (end <= begin) return identity;
  if (chunk == 0) chunk = 1;
  const std::size_t chunks = (end - begin + chunk - 1) / chunk;
  std::vector<T> parts(chunks, identity);
  forEach(0, chunks, [&](std::size_t c) {
    const std::size_t b = begin + c * chunk;
    const std::size_t e = b + chunk < end ? b + chunk : end;
    parts[c] = partial(b, e);
  });
  T acc = identity;
  for (const T& p : parts) acc = combine(acc, p);
  return acc;
}

}  // namespace eddy::parallel

#include "sim/neighbors/cell_list.h"

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <string>

#include "engine/error.h"
#include "engine/parallel.h"

namespace eddy {
namespace {

struct Box {
  glm::vec3 lo{INFINITY}, hi{-INFINITY};
  bool finite = true;
};

// Exclusive prefix sum in place over v[0..n) (v has n + 1 entries; v[n] receives the total). Fixed chunks
// and integer sums, so the result is exact and thread-count independent.
void exclusiveScan(std::vector<std::uint32_t>& v, std::size_t n) {
  constexpr std::size_t kChunk = 1 << 16;
  const std::size_t chunks = (n + kChunk - 1) / kChunk;
  std::vector<std::uint32_t> sums(chunks + 1, 0);
  parallel::forEach(0, chunks, [&](std::size_t c) {
    const std::size_t b = c * kChunk, e = std::min(n, b + kChunk);
    std::uint32_t s = 0;
    for (std::size_t i = b; i < e; ++i) s += v[i];
    sums[c + 1] = s;
  });
  for (std::size_t c = 0; c < chunks; ++c) sums[c + 1] += sums[c];
  parallel::forEach(0, chunks, [&](std::size_t c) {
    const std::size_t b = c * kChunk, e = std::min(n, b + kChunk);
    std::uint32_t s = sums[c];
    for (std::size_t i = b; i < e; ++i) {
      const std::uint32_t count = v[i];
      v[i] = s;
      s += count;
    }
  });
  v[n] = sums[chunks];
}

}  // namespace

void CellList::build(std::span<const glm::vec3> x, float cellSize) {
  build(x, cellSize, glm::vec3(NAN));
}

void CellList::build(std::span<const glm::vec3> x, float cellSize, const glm::vec3& origin) {
  if (!(cellSize > 0.0f) || !std::isfinite(cellSize))
    throw InputError("cell list: cell size must be positive and finite, got " + std::to_string(cellSize));
  const std::size_t n = x.size();
  if (n >= std::size_t(UINT32_MAX)) throw InputError("cell list: more than 2^32 - 1 points");
  order_.clear();
  sortedPos_.clear();
  sortedCell_.clear();
  h_ = cellSize;
  invH_ = 1.0 / h_;
  if (n == 0) {
    hashed_ = false;
    lo_ = dims_ = glm::ivec3(0);
    cellStart_.assign(1, 0);
    return;
  }

  const Box box = parallel::reduce(
      0, n, Box{},
      [&](std::size_t b, std::size_t e) {
        Box r;
        for (std::size_t i = b; i < e; ++i) {
          r.lo = glm::min(r.lo, x[i]);
          r.hi = glm::max(r.hi, x[i]);
          r.finite = r.finite && std::isfinite(x[i].x) && std::isfinite(x[i].y) && std::isfinite(x[i].z);
        }
        return r;
      },
      [](const Box& a, const Box& b) {
        return Box{glm::min(a.lo, b.lo), glm::max(a.hi, b.hi), a.finite && b.finite};
      });
  if (!box.finite) throw NonFiniteError("cell list: a particle position is not finite");
  const glm::vec3 o = std::isnan(origin.x) ? box.lo : origin;
  ox_ = o.x;
  oy_ = o.y;
  oz_ = o.z;

  const glm::dvec3 uLo = lattice(box.lo), uHi = lattice(box.hi);
  for (int a = 0; a < 3; ++a) {
    if (std::abs(std::floor(uLo[a])) >= kMaxCell || std::abs(std::floor(uHi[a])) >= kMaxCell)
      throw InputError("cell list: particles lie more than 2^30 cells (cell size " +
                       std::to_string(cellSize) + " m) from the origin along an axis");
  }
  lo_ = cellOfLattice(uLo);
  const glm::ivec3 hiCell = cellOfLattice(uHi);
  const double cells =
      (double(hiCell.x - lo_.x) + 1.0) * (double(hiCell.y - lo_.y) + 1.0) * (double(hiCell.z - lo_.z) + 1.0);
  const std::size_t maxDense = maxDenseCells_ ? maxDenseCells_ : 8 * n + 4096;
  hashed_ = cells > double(maxDense);
  std::size_t buckets;
  if (!hashed_) {
    dims_ = hiCell - lo_ + 1;
    buckets = std::size_t(cells);
  } else {
    dims_ = glm::ivec3(0);
    buckets = std::bit_ceil(std::max<std::size_t>(2 * n, 64));
    hashMask_ = buckets - 1;
  }

  // Pass 1: each point's cell and bucket, and the bucket counts (integer atomics: order-free, exact).
  cell_.resize(n);
  bucket_.resize(n);
  cellStart_.assign(buckets + 1, 0);
  parallel::forRange(
      0, n,
      [&](std::size_t b, std::size_t e) {
        for (std::size_t i = b; i < e; ++i) {
          const glm::ivec3 c = cellOf(x[i]);
          cell_[i] = c;
          const std::size_t k = hashed_ ? hashIndex(c) : denseIndex(c - lo_);
          bucket_[i] = std::uint32_t(k);
          std::atomic_ref<std::uint32_t>(cellStart_[k]).fetch_add(1, std::memory_order_relaxed);
        }
      },
      4096);
  exclusiveScan(cellStart_, buckets);

  // Pass 2: scatter through per-bucket cursors, then sort each bucket's (few) indices so the order is that
  // of a stable serial scatter whatever the threads did.
  cursor_.assign(cellStart_.begin(), cellStart_.end() - 1);
  order_.resize(n);
  parallel::forRange(
      0, n,
      [&](std::size_t b, std::size_t e) {
        for (std::size_t i = b; i < e; ++i) {
          const std::uint32_t s =
              std::atomic_ref<std::uint32_t>(cursor_[bucket_[i]]).fetch_add(1, std::memory_order_relaxed);
          order_[s] = std::uint32_t(i);
        }
      },
      4096);
  parallel::forRange(
      0, buckets,
      [&](std::size_t b, std::size_t e) {
        for (std::size_t k = b; k < e; ++k) {
          std::uint32_t* first = order_.data() + cellStart_[k];
          std::uint32_t* last = order_.data() + cellStart_[k + 1];
          if (last - first < 2) continue;
          if (last - first <= 32) {  // insertion sort: the runs arrive nearly sorted (one per thread chunk)
            for (std::uint32_t* p = first + 1; p < last; ++p) {
              const std::uint32_t v = *p;
              std::uint32_t* q = p;
              while (q > first && q[-1] > v) {
                *q = q[-1];
                --q;
              }
              *q = v;
            }
          } else {
            std::sort(first, last);
          }
        }
      },
      1024);

  sortedPos_.resize(n);
  if (hashed_) sortedCell_.resize(n);
  parallel::forRange(
      0, n,
      [&](std::size_t b, std::size_t e) {
        for (std::size_t s = b; s < e; ++s) {
          sortedPos_[s] = x[order_[s]];
          if (hashed_) sortedCell_[s] = cell_[order_[s]];
        }
      },
      4096);
}

}  // namespace eddy

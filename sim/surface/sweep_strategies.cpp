#include "sim/surface/sweep_strategies.h"

#include <algorithm>
#include <array>

#include <tbb/parallel_for_each.h>

#include "engine/error.h"
#include "engine/parallel.h"
#include "engine/registry.h"

namespace eddy::surface {

void BlockLayout::set(int nx, int ny, int nz, int blockSize) {
  size = blockSize;
  n[0] = nx;
  n[1] = ny;
  n[2] = nz;
  for (int a = 0; a < 3; ++a) blocks[a] = (n[a] + size - 1) / size;
}

namespace {

// Block coordinate counted from the sweep's starting corner.
inline int fromStart(int b, int s, int nb) {
  return s > 0 ? b : nb - 1 - b;
}

class SerialStrategy final : public SweepStrategy {
 public:
  void sweep(const BlockLayout& L, const int dir[3], const BlockWork& work) override {
    for (int w = 0; w < L.blocks[2]; ++w)
      for (int v = 0; v < L.blocks[1]; ++v)
        for (int u = 0; u < L.blocks[0]; ++u)
          work(fromStart(u, dir[0], L.blocks[0]), fromStart(v, dir[1], L.blocks[1]),
               fromStart(w, dir[2], L.blocks[2]));
  }
};

class WavefrontStrategy final : public SweepStrategy {
 public:
  struct Block {
    int b[3];
  };

  void sweep(const BlockLayout& L, const int dir[3], const BlockWork& work) override {
    const int count = L.count();
    if (count == 0) return;
    if (capacity_ < count) {  // grows only; reused across sweeps and frames
      pending_ = std::make_unique<std::atomic<int>[]>(std::size_t(count));
      capacity_ = count;
    }
    // Predecessors of a block: its upstream face neighbours that exist.
    for (int bz = 0; bz < L.blocks[2]; ++bz)
      for (int by = 0; by < L.blocks[1]; ++by)
        for (int bx = 0; bx < L.blocks[0]; ++bx) {
          const int b[3] = {bx, by, bz};
          int preds = 0;
          for (int a = 0; a < 3; ++a) preds += fromStart(b[a], dir[a], L.blocks[a]) > 0;
          pending_[std::size_t(L.index(bx, by, bz))].store(preds, std::memory_order_relaxed);
        }
    Block start;
    for (int a = 0; a < 3; ++a) start.b[a] = dir[a] > 0 ? 0 : L.blocks[a] - 1;
    tbb::parallel_for_each(&start, &start + 1, [&](const Block& blk, tbb::feeder<Block>& feeder) {
      work(blk.b[0], blk.b[1], blk.b[2]);
      // z first, x last: the feeder runs the last-added task next on this thread, so a thread walks along x,
      // the contiguous direction, and the blocks it just touched are still in its cache.
      for (int a = 2; a >= 0; --a) {
        Block next = blk;
        next.b[a] += dir[a];
        if (next.b[a] < 0 || next.b[a] >= L.blocks[a]) continue;
        // acq_rel: the last predecessor to finish publishes all predecessors' writes to the successor.
        if (pending_[std::size_t(L.index(next.b[0], next.b[1], next.b[2]))].fetch_sub(
                1, std::memory_order_acq_rel) == 1)
          feeder.add(next);
      }
    });
  }

 private:
  std::unique_ptr<std::atomic<int>[]> pending_;
  int capacity_ = 0;
};

class HyperplaneStrategy final : public SweepStrategy {
 public:
  void sweep(const BlockLayout& L, const int dir[3], const BlockWork& work) override {
    if (L.count() == 0) return;
    if (!(L.blocks[0] == shape_[0] && L.blocks[1] == shape_[1] && L.blocks[2] == shape_[2])) build(L);
    const int planes = L.blocks[0] + L.blocks[1] + L.blocks[2] - 2;
    for (int m = 0; m < planes; ++m) {
      const std::size_t b = planeStart_[std::size_t(m)], e = planeStart_[std::size_t(m) + 1];
      parallel::forEach(b, e, [&](std::size_t q) {
        const auto& c = order_[q];
        work(fromStart(c[0], dir[0], L.blocks[0]), fromStart(c[1], dir[1], L.blocks[1]),
             fromStart(c[2], dir[2], L.blocks[2]));
      });
    }
  }

 private:
  // Blocks grouped by u+v+w, x fastest within a plane (so neighbouring tasks share cache lines).
  void build(const BlockLayout& L) {
    for (int a = 0; a < 3; ++a) shape_[a] = L.blocks[a];
    const int planes = L.blocks[0] + L.blocks[1] + L.blocks[2] - 2;
    order_.clear();
    planeStart_.assign(std::size_t(planes) + 1, 0);
    for (int m = 0; m < planes; ++m) {
      planeStart_[std::size_t(m)] = order_.size();
      for (int w = 0; w < L.blocks[2]; ++w)
        for (int v = 0; v < L.blocks[1]; ++v) {
          const int u = m - v - w;
          if (u >= 0 && u < L.blocks[0]) order_.push_back({u, v, w});
        }
    }
    planeStart_[std::size_t(planes)] = order_.size();
  }

  int shape_[3] = {-1, -1, -1};
  std::vector<std::array<int, 3>> order_;
  std::vector<std::size_t> planeStart_;
};

}  // namespace

namespace {

const Registry<SweepStrategy>& schedules() {
  static const Registry<SweepStrategy> table(
      "strategy", {{"wavefront", [] { return std::make_unique<WavefrontStrategy>(); }},
                   {"hyperplane", [] { return std::make_unique<HyperplaneStrategy>(); }},
                   {"serial", [] { return std::make_unique<SerialStrategy>(); }}});
  return table;
}

}  // namespace

std::vector<std::string> strategyNames() {
  return schedules().names();
}

std::unique_ptr<SweepStrategy> makeStrategy(const std::string& name) {
  return schedules().make(name);
}

}  // namespace eddy::surface

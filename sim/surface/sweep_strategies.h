// Parallel schedules for one fast-sweeping pass over a grid cut into blocks.
//
// A sweep in direction s = (sx, sy, sz) (each +1 or -1) must run every block after its upstream face
// neighbours (block - s_a e_a) and before its downstream ones. A block's update reads only points of its own
// block and of its 6 face neighbours, so any schedule that respects those edges gives bitwise the same values
// as the serial sweep: the strategies differ in speed only, never in output. `work` is called once per block
// (never per voxel), possibly from several threads at once for blocks that are not face neighbours.
#pragma once

#include <array>
#include <atomic>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace eddy::surface {

// A non-overlapping partition of an nx*ny*nz lattice into blocks of edge `size` (the last one per axis
// shorter).
struct BlockLayout {
  int size = 16;
  int n[3] = {0, 0, 0};       // points per axis
  int blocks[3] = {0, 0, 0};  // blocks per axis
  int count() const { return blocks[0] * blocks[1] * blocks[2]; }
  int index(int bx, int by, int bz) const { return bx + blocks[0] * (by + blocks[1] * bz); }
  void set(int nx, int ny, int nz, int blockSize);
};

using BlockWork = std::function<void(int bx, int by, int bz)>;

class SweepStrategy {
 public:
  virtual ~SweepStrategy() = default;
  virtual void sweep(const BlockLayout& layout, const int dir[3], const BlockWork& work) = 0;
};

// "wavefront": std::atomic predecessor counts, ready blocks fed through tbb::parallel_for_each's feeder.
// "hyperplane": the Detrixhe-Gibou-Min ordering on blocks: all blocks with u+v+w = m (upstream-relative block
//               coordinates) run in parallel, one barrier per plane.
// "serial": blocks in sweep order on the calling thread (the reference the others reproduce).
std::vector<std::string> strategyNames();
// Throws InputError listing the known names.
std::unique_ptr<SweepStrategy> makeStrategy(const std::string& name);

}  // namespace eddy::surface

#include "sim/velocity/kernels.h"

#include <algorithm>

namespace eddy::kernels {

CoreValue evaluateCore(CoreKind core, float r2, float delta2) {
  delta2 = std::max(delta2, kMinDelta2);
  return core == CoreKind::Gaussian ? gaussian(r2, delta2) : rosenheadMoore(r2, delta2);
}

}  // namespace eddy::kernels

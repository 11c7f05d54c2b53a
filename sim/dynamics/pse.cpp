#include "sim/dynamics/pse.h"

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include <glm/vec4.hpp>

#include "engine/error.h"
#include "engine/parallel.h"

namespace eddy {
namespace {

constexpr std::size_t kGrain = 256;

void check(std::size_t n, std::size_t volumes, std::size_t qs, std::size_t outs, const CellList& cells,
           float nu, float epsilon, float cutoffRatio) {
  if (volumes != n || qs != n || outs != n || cells.size() != n)
    throw InputError("pse: positions (" + std::to_string(n) + "), volumes, field, output and cell list (" +
                     std::to_string(cells.size()) + ") must have the same length");
  if (!(epsilon > 0.0f) || !(nu >= 0.0f) || !(cutoffRatio > 0.0f))
    throw InputError("pse: need epsilon > 0, nu >= 0 and cutoffRatio > 0");
}

// The kernel pieces shared by every pair: eta_eps(r) * nu / eps^2 = scale * exp(-r2 * invEps2).
struct Kernel {
  float invEps2, scale, cutoff;
  Kernel(float nu, float eps, float cutoffRatio)
      : invEps2(1.0f / (eps * eps)),
        scale(float(double(nu) / (double(eps) * eps) * pseKernelConstant(cutoffRatio) /
                    (double(eps) * eps * eps))),
        cutoff(cutoffRatio * eps) {}
};

// Gather over the cell list in slot order: packed[s] = (q, V) of the point in slot s. Out-of-order writes to
// dqdt[order[s]] touch distinct elements. Dense layout: candidates of each run are filtered branch-free into
// a list first (the cutoff test is unpredictable), then the kernel is summed over the list, in the same
// slot order as forEachNeighborSlot.
template <typename Packed, typename Store>
void gather(const CellList& cells, const std::vector<Packed>& packed, const Kernel& k, Store&& store) {
  const auto order = cells.order();
  const auto pos = cells.sortedPositions();
  const float c2 = k.cutoff * k.cutoff;
  parallel::forRange(
      0, cells.size(),
      [&](std::size_t b, std::size_t e) {
        std::vector<std::uint32_t> idx;
        std::vector<float> rr;
        for (std::size_t s = b; s < e; ++s) {
          const Packed pi = packed[s];
          const glm::vec3 p = pos[s];
          decltype(pi.q) acc{0};
          if (!cells.hashed()) {
            std::size_t n = 0;
            cells.forEachCandidateRun(p, k.cutoff, [&](std::uint32_t s0, std::uint32_t s1) {
              if (idx.size() < n + (s1 - s0)) {
                idx.resize(2 * (n + (s1 - s0)));
                rr.resize(idx.size());
              }
              for (std::uint32_t t = s0; t < s1; ++t) {
                const glm::vec3 d = p - pos[t];
                const float r2 = glm::dot(d, d);
                idx[n] = t;
                rr[n] = r2;
                n += r2 <= c2 ? 1 : 0;
              }
            });
            for (std::size_t m = 0; m < n; ++m) {
              const Packed& pj = packed[idx[m]];
              acc += (pj.q - pi.q) * (pj.v * std::exp(-rr[m] * k.invEps2));
            }
          } else {
            cells.forEachNeighborSlot(p, k.cutoff, [&](std::uint32_t t, float r2) {
              const Packed& pj = packed[t];
              acc += (pj.q - pi.q) * (pj.v * std::exp(-r2 * k.invEps2));
            });
          }
          store(order[s], acc * k.scale);
        }
      },
      kGrain);
}

struct PackedVec {
  glm::vec3 q;
  float v;
};
template <typename T>
struct PackedScalar {
  T q;
  float v;
};

template <typename T>
void scalarRates(std::span<const glm::vec3> x, std::span<const float> volume, std::span<const T> q,
                 const CellList& cells, float nu, float epsilon, std::span<T> dqdt, float cutoffRatio) {
  const std::size_t n = x.size();
  check(n, volume.size(), q.size(), dqdt.size(), cells, nu, epsilon, cutoffRatio);
  if (n == 0) return;
  const auto order = cells.order();
  std::vector<PackedScalar<T>> packed(n);
  parallel::forEach(
      0, n,
      [&](std::size_t s) {
        packed[s] = {q[order[s]], volume[order[s]]};
      },
      4096);
  gather(cells, packed, Kernel(nu, epsilon, cutoffRatio), [&](std::uint32_t i, T r) { dqdt[i] = r; });
}

// Every carried field of a vorton, for one fused neighbour pass.
struct Carried {
  glm::vec3 w;
  float r;
  double t, y, s;
  Carried() = default;
  explicit Carried(int) : w(0.0f), r(0.0f), t(0.0), y(0.0), s(0.0) {}
  Carried(const glm::vec3& w_, float r_, double t_, double y_, double s_)
      : w(w_), r(r_), t(t_), y(y_), s(s_) {}
  Carried operator-(const Carried& o) const { return {w - o.w, r - o.r, t - o.t, y - o.y, s - o.s}; }
  Carried operator*(float k) const { return {w * k, r * k, t * k, y * k, s * k}; }
  Carried& operator+=(const Carried& o) {
    w += o.w;
    r += o.r;
    t += o.t;
    y += o.y;
    s += o.s;
    return *this;
  }
};
struct PackedCarried {
  Carried q;
  float v;
};

}  // namespace

void pseRatesCarried(std::span<const glm::vec3> x, std::span<const float> volume, const PseCarriedFields& q,
                     const CellList& cells, const PseCoefficients& nu, float epsilon, PseCarriedRates& out,
                     float cutoffRatio) {
  const std::size_t n = x.size();
  const float largest = std::max({nu.vorticity, nu.density, nu.temperature, nu.fuel, nu.smoke});
  check(n, volume.size(), q.vorticity.size(), out.vorticity.size(), cells, largest, epsilon, cutoffRatio);
  for (std::size_t size : {q.density.size(), q.temperature.size(), q.fuel.size(), q.smoke.size(),
                           out.density.size(), out.temperature.size(), out.fuel.size(), out.smoke.size()})
    if (size != n) throw InputError("pse: every carried field needs one value per particle");
  if (n == 0) return;
  const auto order = cells.order();
  std::vector<PackedCarried> packed(n);
  parallel::forEach(
      0, n,
      [&](std::size_t s) {
        const std::size_t i = order[s];
        packed[s] = {Carried(q.vorticity[i], q.density[i], q.temperature[i], q.fuel[i], q.smoke[i]),
                     volume[i]};
      },
      4096);
  // The kernel at unit coefficient; each field is scaled by its own afterwards.
  gather(cells, packed, Kernel(1.0f, epsilon, cutoffRatio), [&](std::uint32_t i, const Carried& r) {
    out.vorticity[i] = r.w * nu.vorticity;
    out.density[i] = r.r * nu.density;
    out.temperature[i] = r.t * double(nu.temperature);
    out.fuel[i] = r.y * double(nu.fuel);
    out.smoke[i] = r.s * double(nu.smoke);
  });
}

double pseKernelConstant(float cutoffRatio) {
  const double c = cutoffRatio;
  const double inside = std::erf(c) - 8.0 / (3.0 * std::sqrt(std::numbers::pi)) * std::exp(-c * c) *
                                          (0.5 * c * c * c + 0.75 * c);
  return 4.0 / (std::pow(std::numbers::pi, 1.5) * inside);
}

void pseRates(std::span<const glm::vec3> x, std::span<const float> volume, std::span<const glm::vec3> q,
              const CellList& cells, float nu, float epsilon, std::span<glm::vec3> dqdt, float cutoffRatio) {
  const std::size_t n = x.size();
  check(n, volume.size(), q.size(), dqdt.size(), cells, nu, epsilon, cutoffRatio);
  if (n == 0) return;
  const auto order = cells.order();
  std::vector<PackedVec> packed(n);
  parallel::forEach(
      0, n,
      [&](std::size_t s) {
        packed[s] = {q[order[s]], volume[order[s]]};
      },
      4096);
  gather(cells, packed, Kernel(nu, epsilon, cutoffRatio),
         [&](std::uint32_t i, const glm::vec3& r) { dqdt[i] = r; });
}

void pseRates(std::span<const glm::vec3> x, std::span<const float> volume, std::span<const float> q,
              const CellList& cells, float nu, float epsilon, std::span<float> dqdt, float cutoffRatio) {
  scalarRates(x, volume, q, cells, nu, epsilon, dqdt, cutoffRatio);
}

void pseRates(std::span<const glm::vec3> x, std::span<const float> volume, std::span<const double> q,
              const CellList& cells, float nu, float epsilon, std::span<double> dqdt, float cutoffRatio) {
  scalarRates(x, volume, q, cells, nu, epsilon, dqdt, cutoffRatio);
}

float pseMaxRate(std::span<const glm::vec3> x, std::span<const float> volume, const CellList& cells, float nu,
                 float epsilon, float cutoffRatio) {
  const std::size_t n = x.size();
  check(n, volume.size(), n, n, cells, nu, epsilon, cutoffRatio);
  if (n < 2) return 0.0f;
  const Kernel k(nu, epsilon, cutoffRatio);
  const auto order = cells.order();
  const auto pos = cells.sortedPositions();
  return parallel::reduce(
      0, n, 0.0f,
      [&](std::size_t b, std::size_t e) {
        float m = 0.0f;
        for (std::size_t s = b; s < e; ++s) {
          float sum = 0.0f;
          cells.forEachNeighborSlot(pos[s], k.cutoff, [&](std::uint32_t t, float r2) {
            if (t != s) sum += volume[order[t]] * std::exp(-r2 * k.invEps2);
          });
          m = std::max(m, sum * k.scale);
        }
        return m;
      },
      [](float a, float b) { return std::max(a, b); }, 1024);
}

}  // namespace eddy

// Cartesian Taylor machinery of the treecode (sim/velocity/treecode_solver.cpp): multi-index tables, the
// derivative recurrence of radial Green's functions, and the multipole-to-local translation (M2L) unrolled at
// compile time for each order, vectorized over 8 source cells.
//
// Multi-indices n = (nx, ny, nz) with |n| <= P are numbered in graded order (all of order 0, then 1, ...;
// within an order nx descending, then ny), so the indices of order <= p < P are a prefix: tables built for
// the largest order serve every lower one.
//
// Derivatives. For G(d) = F(|d|^2 / 2) (the Rosenhead-Moore G = (|d|^2 + e^2)^(-1/2), or 1/|d| with e = 0),
//   R^(m)_0 = F^(m),   R^(m)_(n + e_i) = d_i R^(m+1)_n + n_i R^(m+1)_(n - e_i),   D_n = R^(0)_n = d^n G /
//   dd^n.
// Evaluated on the direction scaled to |d|^2 + e^2 = 1, where F^(m) = (-1)^m (2m - 1)!! exactly; then
// D_n = Dhat_n q^(|n| + 1), q = (|d|^2 + e^2)^(-1/2). No intermediate power of q can overflow.
//
// M2L to order p: L_n += sum_(|m| <= p - |n|) Mt_m D_(n + m), Mt_m = (-1)^|m| sum_j s_j r_j^m / m!.
// The error of a pair translated to order p falls as ((rho_A + r_B) / |d|)^(p+1) for psi (one power less for
// the velocity), which is what lets the treecode pick each pair's order from its separation ratio.
#pragma once

#include <array>
#include <cstddef>
#include <utility>

namespace eddy::multipole {

constexpr int countUpTo(int k) {
  return k < 0 ? 0 : (k + 1) * (k + 2) * (k + 3) / 6;
}
// Number of (n, m) pairs with |n| + |m| <= p: C(p + 6, 6).
constexpr int pairCount(int p) {
  long c = 1;
  for (int i = 1; i <= 6; ++i) c = c * (p + i) / i;
  return int(c);
}

template <int P>
struct Index {
  static constexpr int S = countUpTo(P);
  std::array<std::array<int, 3>, S> n{};
  std::array<int, S> order{}, axis{}, prev{}, prev2{};  // n = prev + e_axis; prev2 = prev - e_axis (S: none)
  std::array<float, S> coef{};                          // prev's axis component (0 when prev2 is absent)
  std::array<double, S> invDiv{};            // 1 / n's axis component (1 for n = 0): monomials divide by it
  std::array<std::array<int, 3>, S> plus{};  // index of n + e_a, -1 beyond order P
  int lookup[P + 1][P + 1][P + 1]{};

  constexpr Index() {
    int count = 0;
    for (int o = 0; o <= P; ++o) {
      for (int a = o; a >= 0; --a) {
        for (int b = o - a; b >= 0; --b) {
          n[count] = {a, b, o - a - b};
          order[count] = o;
          lookup[a][b][o - a - b] = count;
          ++count;
        }
      }
    }
    for (int i = 0; i < S; ++i) {
      const auto m = n[i];
      for (int a = 0; a < 3; ++a) {
        auto up = m;
        ++up[a];
        plus[i][a] = order[i] < P ? lookup[up[0]][up[1]][up[2]] : -1;
      }
      if (i == 0) {
        invDiv[i] = 1.0;
        prev[i] = prev2[i] = S;
        continue;
      }
      const int ax = m[2] > 0 ? 2 : m[1] > 0 ? 1 : 0;
      auto p = m;
      --p[ax];
      axis[i] = ax;
      prev[i] = lookup[p[0]][p[1]][p[2]];
      invDiv[i] = 1.0 / double(m[ax]);
      coef[i] = float(p[ax]);
      if (p[ax] > 0) {
        auto p2 = p;
        --p2[ax];
        prev2[i] = lookup[p2[0]][p2[1]][p2[2]];
      } else {
        prev2[i] = S;
      }
    }
  }
  constexpr int sum(int i, int j) const {
    return lookup[n[i][0] + n[j][0]][n[i][1] + n[j][1]][n[i][2] + n[j][2]];
  }
};

template <int P>
inline constexpr Index<P> kIndex{};

// y^n / n! for the first `count` multi-indices (count <= Index<P>::S).
template <int P, typename T>
void monomials(const Index<P>& ix, const T y[3], int count, T* out) {
  out[0] = T(1);
  for (int i = 1; i < count; ++i) out[i] = out[ix.prev[i]] * (y[ix.axis[i]] * T(ix.invDiv[i]));
}

constexpr int kLanes = 8;
typedef float v8 __attribute__((vector_size(4 * kLanes)));

// Calls f(std::integral_constant<int, I>) for I = 0 .. N-1, unrolled.
template <int N, typename F>
__attribute__((always_inline)) inline void unroll(F&& f) {
  [&]<int... I>(std::integer_sequence<int, I...>) __attribute__((always_inline)) {
    (f(std::integral_constant<int, I>{}), ...);
  }
  (std::make_integer_sequence<int, N>{});
}

// One M2L batch of order p (p <= P) for 8 source cells at once (one per lane):
//   dhat: the scaled directions (3 vectors), q: (|d|^2 + e^2)^(-1/2);
//   mom:  lane-major moments, component k of multi-index j at mom[k * stride + j] (j < S(p) read);
//   rec:  scratch of 2 x (S(P) + 1) vectors;
//   acc:  lane-wise local accumulators, component k of n at acc[k * Index<P>::S + n] (n < S(p) written).
template <int P, int p>
__attribute__((always_inline)) inline void m2lBatch(const v8 dhat[3], v8 q, const v8* mom, int stride,
                                                    v8* rec, v8* acc) {
  static_assert(p <= P);
  constexpr int S = Index<P>::S;
  const v8 zero = {};
  v8* cur = rec;
  v8* nxt = rec + (S + 1);
  cur[S] = nxt[S] = zero;
  // Scaled derivatives R^(m) for m = p .. 0; R^(m) is needed for |n| <= p - m.
  constexpr auto factor = [](int m) {
    float f = 1.0f;
    for (int k = 1; k <= m; ++k) f *= -float(2 * k - 1);
    return f;
  };
  unroll<p + 1>([&](auto mm) __attribute__((always_inline)) {
    constexpr int m = p - decltype(mm)::value;
    nxt[0] = zero + factor(m);
    unroll<countUpTo(p - m)>([&](auto ii) __attribute__((always_inline)) {
      constexpr int i = decltype(ii)::value;
      if constexpr (i > 0) {
        if constexpr (kIndex<P>.prev2[i] == S) {
          nxt[i] = dhat[kIndex<P>.axis[i]] * cur[kIndex<P>.prev[i]];
        } else {
          nxt[i] =
              dhat[kIndex<P>.axis[i]] * cur[kIndex<P>.prev[i]] + kIndex<P>.coef[i] * cur[kIndex<P>.prev2[i]];
        }
      }
    });
    std::swap(cur, nxt);
  });
  // D_n = Dhat_n q^(|n| + 1).
  v8 pw = q;
  unroll<countUpTo(p)>([&](auto ii) __attribute__((always_inline)) {
    constexpr int i = decltype(ii)::value;
    if constexpr (i > 0 && kIndex<P>.order[i] != kIndex<P>.order[i - 1]) pw *= q;
    cur[i] *= pw;
  });
  // L_n += sum_m Mt_m D_(n+m), two independent sets of sums per n so FMA latency does not serialize.
  unroll<countUpTo(p)>([&](auto ii) __attribute__((always_inline)) {
    constexpr int i = decltype(ii)::value;
    constexpr int len = countUpTo(p - kIndex<P>.order[i]);
    v8 a0 = zero, a1 = zero, a2 = zero, b0 = zero, b1 = zero, b2 = zero;
    unroll<len>([&](auto jj) __attribute__((always_inline)) {
      constexpr int j = decltype(jj)::value;
      constexpr int k = kIndex<P>.sum(i, j);
      const v8 dk = cur[k];
      if constexpr (j % 2 == 0) {
        a0 += mom[j] * dk;
        a1 += mom[stride + j] * dk;
        a2 += mom[2 * stride + j] * dk;
      } else {
        b0 += mom[j] * dk;
        b1 += mom[stride + j] * dk;
        b2 += mom[2 * stride + j] * dk;
      }
    });
    acc[i] += a0 + b0;
    acc[S + i] += a1 + b1;
    acc[2 * S + i] += a2 + b2;
  });
}

}  // namespace eddy::multipole

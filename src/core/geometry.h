#pragma once
// Small geometric kernels shared by modules that need them on their own
// vector types.
#include <array>
#include <type_traits>

namespace holefill {

// Squared distance from p to triangle abc (Ericson, Real-Time Collision
// Detection, 5.1.5: the closest point by its Voronoi region). V is any
// 3-vector read by [0..2] (Vec3f, std::array<double, 3>); the arithmetic is
// in its scalar type.
template <class V>
auto squared_distance_to_triangle(const V& p, const V& a, const V& b, const V& c) {
  using T = std::remove_cvref_t<decltype(p[0])>;
  using A = std::array<T, 3>;
  const auto sub = [](const auto& u, const auto& w) { return A{T(u[0] - w[0]), T(u[1] - w[1]), T(u[2] - w[2])}; };
  const auto dot = [](const A& u, const A& w) { return u[0] * w[0] + u[1] * w[1] + u[2] * w[2]; };
  const auto along = [](const auto& o, const A& d, T s) {  // o + d s
    return A{T(o[0] + d[0] * s), T(o[1] + d[1] * s), T(o[2] + d[2] * s)};
  };
  const auto to = [&](const auto& q) {
    const A d = sub(p, q);
    return dot(d, d);
  };
  const A ab = sub(b, a), ac = sub(c, a), ap = sub(p, a);
  const T d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return to(a);
  const A bp = sub(p, b);
  const T d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return to(b);
  const T vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return to(along(a, ab, d1 / (d1 - d3)));
  const A cp = sub(p, c);
  const T d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return to(c);
  const T vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return to(along(a, ac, d2 / (d2 - d6)));
  const T va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return to(along(b, sub(c, b), (d4 - d3) / ((d4 - d3) + (d5 - d6))));
  const T denom = T(1) / (va + vb + vc);
  return to(along(along(a, ab, vb * denom), ac, vc * denom));
}

}  // namespace holefill

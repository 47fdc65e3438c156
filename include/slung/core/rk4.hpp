#pragma once
// The one classical Runge-Kutta 4 step of slung, for any state type (header only, no heap,
// no exceptions). Used by the plant, the attitude, eq. (12) and the reference model.

#include <type_traits>

namespace slung {

/// x + c k, component by component: how rk4_step advances a state along a derivative by
/// default (Eigen vectors and matrices, or any type with these operators).
struct AddScaled {
  template <class X, class K>
  X operator()(const X& x, const K& k, double c) const {
    return x + c * k;
  }
};

/// k1 + 2 k2 + 2 k3 + k4, left to right. A state type may overload it (found by argument-
/// dependent lookup) to fuse the sum component by component.
template <class K>
K rk4_weighted_sum(const K& k1, const K& k2, const K& k3, const K& k4) {
  return k1 + 2.0 * k2 + 2.0 * k3 + k4;
}

/// One classical RK4 step of length h for x' = f(x):
///
///   k1 = f(x), k2 = f(x + h/2 k1), k3 = f(x + h/2 k2), k4 = f(x + h k3)
///   x(t + h) = x + h/6 (k1 + 2 k2 + 2 k3 + k4)
///
/// f(x) returns the derivative K by value; K needs k + k and double * k (component-wise);
/// advance(x, k, c) returns x + c k. The floating-point order is fixed: each stage is
/// x + c k with c = 0.5 h or h, the weights are summed left to right, ((k1 + 2 k2) + 2 k3)
/// + k4, and the step is x + (h / 6) sum.
template <class X, class F, class Advance = AddScaled>
[[nodiscard]] X rk4_step(const X& x, double h, F&& f, Advance&& advance = {}) {
  using K = std::remove_cvref_t<std::invoke_result_t<F&, const X&>>;
  const K k1 = f(x);
  const K k2 = f(advance(x, k1, 0.5 * h));
  const K k3 = f(advance(x, k2, 0.5 * h));
  const K k4 = f(advance(x, k3, h));
  const K sum = rk4_weighted_sum(k1, k2, k3, k4);
  return advance(x, sum, h / 6.0);
}

}  // namespace slung

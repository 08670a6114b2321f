// Gauss-Legendre rules of run-time order. Boost.Math ships Gauss-Legendre
// only for compile-time orders, and the integrators here choose theirs at run
// time, so the nodes are computed by Newton iteration on P_n.
#pragma once

#include <utility>
#include <vector>

namespace vs {

/// Nodes and weights of the n-point Gauss-Legendre rule on [-1, 1].
std::vector<std::pair<double, double>> gaussLegendre(int n);

}  // namespace vs

#pragma once
// Internal to geometry/sample: the polynomial smooth minimum / maximum (C1) that blends the
// analytic tooth, gum and neighbour shapes. k is the blend radius (mm).

#include <algorithm>

namespace crownprep::geo::detail {

inline double smin(double a, double b, double k) {
    const double h = std::clamp(0.5 + 0.5 * (b - a) / k, 0.0, 1.0);
    return b + (a - b) * h - k * h * (1.0 - h);
}
inline double smax(double a, double b, double k) { return -smin(-a, -b, k); }

}  // namespace crownprep::geo::detail

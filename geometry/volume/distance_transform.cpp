#include "geometry/volume/distance_transform.h"

#include <cmath>
#include <limits>
#include <string>

namespace crownprep::geo {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

/// 1-D lower envelope of parabolas: d[q] = min_p f[p] + ((q - p)·s)². Entries with f = inf are
/// skipped so that inf - inf never appears.
void edt_1d(const double* f, int n, double s, double* d, int* v, double* z) {
    int k = -1;
    for (int q = 0; q < n; ++q) {
        if (f[q] == kInf) continue;
        const double xq = q * s;
        if (k < 0) {
            k = 0;
            v[0] = q;
            z[0] = -kInf;
            z[1] = kInf;
            continue;
        }
        double inter;
        while (true) {
            const double xv = v[k] * s;
            inter = ((f[q] + xq * xq) - (f[v[k]] + xv * xv)) / (2.0 * (xq - xv));
            if (inter <= z[k]) --k;  // z[0] = -inf stops this at k = 0
            else break;
        }
        ++k;
        v[k] = q;
        z[k] = inter;
        z[k + 1] = kInf;
    }
    if (k < 0) {
        for (int q = 0; q < n; ++q) d[q] = kInf;
        return;
    }
    int j = 0;
    for (int q = 0; q < n; ++q) {
        const double xq = q * s;
        while (z[j + 1] < xq) ++j;
        const double dx = xq - v[j] * s;
        d[q] = dx * dx + f[v[j]];
    }
}
}  // namespace

Result<std::vector<double>> squared_distance_transform(const std::vector<std::uint8_t>& mask,
                                                       const std::array<int, 3>& dims,
                                                       const Eigen::Vector3d& spacing_mm) {
    for (int a = 0; a < 3; ++a) {
        if (dims[a] <= 0)
            return Error{ErrorCode::InvalidInput, "distance transform: dimension " + std::to_string(a) + " is " +
                                                      std::to_string(dims[a])};
        if (!std::isfinite(spacing_mm[a]) || !(spacing_mm[a] > 0))
            return Error{ErrorCode::InvalidInput, "distance transform: spacing must be finite and positive"};
    }
    const std::size_t n = std::size_t(dims[0]) * std::size_t(dims[1]) * std::size_t(dims[2]);
    if (mask.size() != n)
        return Error{ErrorCode::InvalidInput, "distance transform: mask has " + std::to_string(mask.size()) +
                                                  " entries, dims need " + std::to_string(n)};
    std::vector<double> out(n);
    for (std::size_t t = 0; t < n; ++t) out[t] = mask[t] ? 0.0 : kInf;

    const int longest = std::max(dims[0], std::max(dims[1], dims[2]));
    const auto len_max = static_cast<std::size_t>(longest);
    std::vector<double> f(len_max), d(len_max), z(len_max + 1);
    std::vector<int> v(len_max);
    const std::size_t stride[3] = {1, std::size_t(dims[0]), std::size_t(dims[0]) * std::size_t(dims[1])};
    for (int axis = 0; axis < 3; ++axis) {
        const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
        const int len = dims[axis];
        for (int u2 = 0; u2 < dims[a2]; ++u2)
            for (int u1 = 0; u1 < dims[a1]; ++u1) {
                const std::size_t base = std::size_t(u1) * stride[a1] + std::size_t(u2) * stride[a2];
                bool any = false;
                for (int q = 0; q < len; ++q) {
                    f[std::size_t(q)] = out[base + std::size_t(q) * stride[axis]];
                    any = any || f[std::size_t(q)] != kInf;
                }
                if (!any) continue;
                edt_1d(f.data(), len, spacing_mm[axis], d.data(), v.data(), z.data());
                for (int q = 0; q < len; ++q) out[base + std::size_t(q) * stride[axis]] = d[std::size_t(q)];
            }
    }
    return out;
}

}  // namespace crownprep::geo

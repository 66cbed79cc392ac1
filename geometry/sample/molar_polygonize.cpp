#include "geometry/sample/molar_polygonize.h"

#include "geometry/core/parallel.h"

#include <algorithm>
#include <cmath>
#include <thread>
#include <unordered_map>

namespace crownprep::geo::detail {
namespace {

double signed_volume(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                     const Eigen::Vector3d& d) {
    return (b - a).dot((c - a).cross(d - a));
}

Eigen::Vector3d newton_step(const ImplicitFn& f, const Eigen::Vector3d& p, double max_step) {
    const double eps = 1e-5;
    const double f0 = f(p);
    const Eigen::Vector3d g((f(p + Eigen::Vector3d(eps, 0, 0)) - f0) / eps,
                            (f(p + Eigen::Vector3d(0, eps, 0)) - f0) / eps,
                            (f(p + Eigen::Vector3d(0, 0, eps)) - f0) / eps);
    const double g2 = g.squaredNorm();
    if (g2 < 1e-12) return p;
    Eigen::Vector3d step = -f0 / g2 * g;
    const double len = step.norm();
    if (len > max_step) step *= max_step / len;
    return p + step;
}

}  // namespace

Eigen::Vector3d project_to_zero_set(const ImplicitFn& f, Eigen::Vector3d p, int steps) {
    for (int i = 0; i < steps; ++i) p = newton_step(f, p, 0.5);
    return p;
}

MeshArrays polygonize(const ImplicitFn& f, const Eigen::AlignedBox3d& box, double cell_mm,
                      int relax_iterations, const std::function<bool()>& cancel) {
    MeshArrays out;
    const Eigen::Vector3d size = box.sizes();
    const int nx = static_cast<int>(std::ceil(size.x() / cell_mm)) + 1;
    const int ny = static_cast<int>(std::ceil(size.y() / cell_mm)) + 1;
    const int nz = static_cast<int>(std::ceil(size.z() / cell_mm)) + 1;
    const Eigen::Vector3d origin = box.min();
    auto node_pos = [&](int i, int j, int k) {
        return Eigen::Vector3d(origin.x() + i * cell_mm, origin.y() + j * cell_mm,
                               origin.z() + k * cell_mm);
    };
    const std::size_t n_nodes = static_cast<std::size_t>(nx) * ny * nz;
    std::vector<double> val(n_nodes);
    parallel_for(static_cast<std::size_t>(nz), 2, [&](std::size_t k0, std::size_t k1) {
        for (std::size_t k = k0; k < k1; ++k)
            for (int j = 0; j < ny; ++j)
                for (int i = 0; i < nx; ++i) {
                    double v = f(node_pos(i, j, static_cast<int>(k)));
                    // Outside on the box faces: the surface cannot reach the grid border.
                    if (i == 0 || j == 0 || k == 0 || i == nx - 1 || j == ny - 1 ||
                        static_cast<int>(k) == nz - 1)
                        v = std::max(v, 1e-3);
                    // No exact zeros: a node is either inside (< 0) or outside (> 0).
                    if (std::abs(v) < 1e-9) v = 1e-9;
                    val[(k * ny + j) * nx + i] = v;
                }
    }, 1);  // slices are heavy: two threads whatever their number
    if (cancel && cancel()) return out;

    std::unordered_map<std::uint64_t, std::uint32_t> edge_vertex;
    edge_vertex.reserve(n_nodes / 8);
    auto node_index = [&](int i, int j, int k) {
        return (static_cast<std::size_t>(k) * ny + j) * nx + i;
    };
    // The six Kuhn tetrahedra of a cube share the diagonal from corner 0 to corner 7.
    static constexpr int kPerm[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2},
                                        {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
    for (int k = 0; k + 1 < nz; ++k) {
        for (int j = 0; j + 1 < ny; ++j) {
            for (int i = 0; i + 1 < nx; ++i) {
                double cv[8];
                std::size_t cn[8];
                int n_in = 0;
                for (int b = 0; b < 8; ++b) {
                    cn[b] = node_index(i + (b & 1), j + ((b >> 1) & 1), k + ((b >> 2) & 1));
                    cv[b] = val[cn[b]];
                    n_in += cv[b] < 0;
                }
                if (n_in == 0 || n_in == 8) continue;
                auto corner_pos = [&](int b) {
                    return node_pos(i + (b & 1), j + ((b >> 1) & 1), k + ((b >> 2) & 1));
                };
                // Edge between corners bl ⊂ bh (Kuhn edges always join comparable corners).
                auto cut = [&](int ba, int bb) -> std::uint32_t {
                    const int bl = (ba & bb) == ba ? ba : bb;
                    const int bh = bl == ba ? bb : ba;
                    const std::uint64_t key =
                        static_cast<std::uint64_t>(cn[bl]) * 7 + ((bh & ~bl) - 1);
                    auto [it, inserted] = edge_vertex.try_emplace(
                        key, static_cast<std::uint32_t>(out.positions.size()));
                    if (inserted) {
                        const double t = cv[bl] / (cv[bl] - cv[bh]);
                        out.positions.push_back(corner_pos(bl) +
                                                t * (corner_pos(bh) - corner_pos(bl)));
                    }
                    return it->second;
                };
                for (const auto& perm : kPerm) {
                    int c[4];
                    c[0] = 0;
                    c[1] = 1 << perm[0];
                    c[2] = c[1] | (1 << perm[1]);
                    c[3] = 7;
                    int ins[4], outs[4], ni = 0, no = 0;
                    for (int v = 0; v < 4; ++v) {
                        if (cv[c[v]] < 0)
                            ins[ni++] = c[v];
                        else
                            outs[no++] = c[v];
                    }
                    if (ni == 0 || ni == 4) continue;
                    if (ni == 1 || ni == 3) {
                        const int a = ni == 1 ? ins[0] : outs[0];
                        int bcd[3];
                        for (int v = 0, m = 0; v < 4; ++v)
                            if (c[v] != a) bcd[m++] = c[v];
                        if (signed_volume(corner_pos(a), corner_pos(bcd[0]), corner_pos(bcd[1]),
                                          corner_pos(bcd[2])) < 0)
                            std::swap(bcd[1], bcd[2]);
                        const std::uint32_t p0 = cut(a, bcd[0]), p1 = cut(a, bcd[1]),
                                            p2 = cut(a, bcd[2]);
                        if (ni == 1)
                            out.triangles.push_back({p0, p1, p2});
                        else
                            out.triangles.push_back({p0, p2, p1});
                    } else {
                        const int a = ins[0], b = ins[1];
                        int cc = outs[0], d = outs[1];
                        if (signed_volume(corner_pos(a), corner_pos(b), corner_pos(cc),
                                          corner_pos(d)) < 0)
                            std::swap(cc, d);
                        const std::uint32_t ac = cut(a, cc), ad = cut(a, d), bd = cut(b, d),
                                            bc = cut(b, cc);
                        out.triangles.push_back({ac, ad, bd});
                        out.triangles.push_back({ac, bd, bc});
                    }
                }
            }
        }
        if (cancel && (k % 16 == 0) && cancel()) return MeshArrays{};
    }

    // Relaxation: tangential Laplacian smoothing, then a Newton step back onto f = 0.
    const std::size_t nv = out.positions.size();
    std::vector<Eigen::Vector3d> sum(nv), normal(nv);
    std::vector<int> count(nv);
    const double max_step = 0.5 * cell_mm;
    for (int it = 0; it <= relax_iterations; ++it) {
        if (cancel && cancel()) return MeshArrays{};
        if (it < relax_iterations) {
            std::fill(sum.begin(), sum.end(), Eigen::Vector3d::Zero());
            std::fill(normal.begin(), normal.end(), Eigen::Vector3d::Zero());
            std::fill(count.begin(), count.end(), 0);
            for (const auto& t : out.triangles) {
                const Eigen::Vector3d& a = out.positions[t[0]];
                const Eigen::Vector3d& b = out.positions[t[1]];
                const Eigen::Vector3d& c = out.positions[t[2]];
                const Eigen::Vector3d n = (b - a).cross(c - a);
                for (int m = 0; m < 3; ++m) {
                    sum[t[m]] += out.positions[t[(m + 1) % 3]] + out.positions[t[(m + 2) % 3]];
                    count[t[m]] += 2;
                    normal[t[m]] += n;
                }
            }
            for (std::size_t v = 0; v < nv; ++v) {
                if (!count[v]) continue;
                Eigen::Vector3d d = sum[v] / count[v] - out.positions[v];
                const double nn = normal[v].norm();
                if (nn > 0) {
                    const Eigen::Vector3d n = normal[v] / nn;
                    d -= d.dot(n) * n;
                }
                out.positions[v] += 0.6 * d;
            }
        }
        parallel_for(nv, 2, [&](std::size_t v0, std::size_t v1) {
            for (std::size_t v = v0; v < v1; ++v)
                out.positions[v] = newton_step(f, out.positions[v], max_step);
        }, 1);
    }
    return out;
}

MeshArrays cut_positive(const MeshArrays& mesh, const std::vector<double>& g_in) {
    MeshArrays out;
    std::vector<double> g = g_in;
    for (double& v : g)
        if (std::abs(v) < 1e-9) v = 1e-9;
    std::vector<std::uint32_t> remap(mesh.positions.size(), UINT32_MAX);
    auto keep = [&](std::uint32_t v) {
        if (remap[v] == UINT32_MAX) {
            remap[v] = static_cast<std::uint32_t>(out.positions.size());
            out.positions.push_back(mesh.positions[v]);
        }
        return remap[v];
    };
    std::unordered_map<std::uint64_t, std::uint32_t> cut_vertex;
    auto cut = [&](std::uint32_t a, std::uint32_t b) {
        const std::uint32_t lo = std::min(a, b), hi = std::max(a, b);
        const std::uint64_t key = (static_cast<std::uint64_t>(lo) << 32) | hi;
        auto [it, inserted] =
            cut_vertex.try_emplace(key, static_cast<std::uint32_t>(out.positions.size()));
        if (inserted) {
            const double t = g[lo] / (g[lo] - g[hi]);
            out.positions.push_back(mesh.positions[lo] +
                                    t * (mesh.positions[hi] - mesh.positions[lo]));
        }
        return it->second;
    };
    for (const auto& t : mesh.triangles) {
        const int pos = (g[t[0]] > 0) + (g[t[1]] > 0) + (g[t[2]] > 0);
        if (pos == 0) continue;
        if (pos == 3) {
            out.triangles.push_back({keep(t[0]), keep(t[1]), keep(t[2])});
            continue;
        }
        // Rotate so that the odd vertex out is first, keeping the orientation.
        int r = 0;
        for (int m = 0; m < 3; ++m) {
            const bool pm = g[t[m]] > 0;
            if ((pos == 1 && pm) || (pos == 2 && !pm)) r = m;
        }
        const std::uint32_t v0 = t[r], v1 = t[(r + 1) % 3], v2 = t[(r + 2) % 3];
        if (pos == 1) {
            out.triangles.push_back({keep(v0), cut(v0, v1), cut(v0, v2)});
        } else {
            const std::uint32_t p01 = cut(v0, v1), p20 = cut(v2, v0);
            const std::uint32_t k1 = keep(v1), k2 = keep(v2);
            out.triangles.push_back({p01, k1, k2});
            out.triangles.push_back({p01, k2, p20});
        }
    }
    return out;
}

std::vector<std::vector<std::uint32_t>> boundary_loops(const MeshArrays& mesh) {
    std::unordered_map<std::uint64_t, int> directed;
    directed.reserve(mesh.triangles.size() * 3);
    auto key = [](std::uint32_t a, std::uint32_t b) {
        return (static_cast<std::uint64_t>(a) << 32) | b;
    };
    for (const auto& t : mesh.triangles)
        for (int m = 0; m < 3; ++m) ++directed[key(t[m], t[(m + 1) % 3])];
    std::unordered_map<std::uint32_t, std::uint32_t> next;
    for (const auto& t : mesh.triangles)
        for (int m = 0; m < 3; ++m) {
            const std::uint32_t a = t[m], b = t[(m + 1) % 3];
            if (!directed.count(key(b, a))) next[a] = b;
        }
    std::vector<std::vector<std::uint32_t>> loops;
    std::vector<std::uint32_t> starts;
    for (const auto& [a, b] : next) starts.push_back(a);
    std::sort(starts.begin(), starts.end());  // deterministic order
    std::unordered_map<std::uint32_t, bool> used;
    for (std::uint32_t s : starts) {
        if (used[s]) continue;
        std::vector<std::uint32_t> loop;
        std::uint32_t v = s;
        while (!used[v]) {
            used[v] = true;
            loop.push_back(v);
            auto it = next.find(v);
            if (it == next.end()) break;
            v = it->second;
        }
        loops.push_back(std::move(loop));
    }
    std::stable_sort(loops.begin(), loops.end(),
                     [](const auto& a, const auto& b) { return a.size() > b.size(); });
    return loops;
}

}  // namespace crownprep::geo::detail

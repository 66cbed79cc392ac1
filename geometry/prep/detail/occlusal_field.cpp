#include "geometry/prep/detail/occlusal_field.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>

#include "geometry/prep/detail/axis_frame.h"

namespace crownprep::geo::prep_detail {

namespace {

std::uint64_t edge_key(std::uint32_t a, std::uint32_t b) {
    return (static_cast<std::uint64_t>(a) << 32) | b;
}

/// A triangle faces up when its projected area is at least this fraction of its area (n.z / |n|).
constexpr double kUpwardRatio = 1e-3;

}  // namespace

OcclusalField::Buckets OcclusalField::make_buckets(
    const std::vector<Eigen::Vector2d>& xy, const std::vector<std::array<std::uint32_t, 3>>& tris,
    double cell) {
    Buckets b;
    b.cell = cell;
    Eigen::Vector2d lo = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity());
    Eigen::Vector2d hi = -lo;
    for (const auto& t : tris)
        for (auto v : t) {
            lo = lo.cwiseMin(xy[v]);
            hi = hi.cwiseMax(xy[v]);
        }
    if (tris.empty()) return b;
    b.lo = lo - Eigen::Vector2d::Constant(1e-6);
    b.nx = std::max(1, static_cast<int>(std::ceil((hi.x() - b.lo.x()) / cell)) + 1);
    b.ny = std::max(1, static_cast<int>(std::ceil((hi.y() - b.lo.y()) / cell)) + 1);
    const std::size_t ncell = static_cast<std::size_t>(b.nx) * static_cast<std::size_t>(b.ny);
    std::vector<std::uint32_t> count(ncell + 1, 0);
    auto range = [&](const std::array<std::uint32_t, 3>& t, int& i0, int& i1, int& j0, int& j1) {
        Eigen::Vector2d tl = xy[t[0]].cwiseMin(xy[t[1]]).cwiseMin(xy[t[2]]);
        Eigen::Vector2d th = xy[t[0]].cwiseMax(xy[t[1]]).cwiseMax(xy[t[2]]);
        i0 = std::clamp(static_cast<int>((tl.x() - b.lo.x()) / cell), 0, b.nx - 1);
        i1 = std::clamp(static_cast<int>((th.x() - b.lo.x()) / cell), 0, b.nx - 1);
        j0 = std::clamp(static_cast<int>((tl.y() - b.lo.y()) / cell), 0, b.ny - 1);
        j1 = std::clamp(static_cast<int>((th.y() - b.lo.y()) / cell), 0, b.ny - 1);
    };
    for (const auto& t : tris) {
        int i0, i1, j0, j1;
        range(t, i0, i1, j0, j1);
        for (int j = j0; j <= j1; ++j)
            for (int i = i0; i <= i1; ++i) ++count[static_cast<std::size_t>(j * b.nx + i) + 1];
    }
    for (std::size_t c = 0; c < ncell; ++c) count[c + 1] += count[c];
    b.start = count;
    b.items.resize(count[ncell]);
    std::vector<std::uint32_t> fill(count.begin(), count.end() - 1);
    for (std::uint32_t k = 0; k < tris.size(); ++k) {
        int i0, i1, j0, j1;
        range(tris[k], i0, i1, j0, j1);
        for (int j = j0; j <= j1; ++j)
            for (int i = i0; i <= i1; ++i)
                b.items[fill[static_cast<std::size_t>(j * b.nx + i)]++] = k;
    }
    return b;
}

std::optional<OcclusalField::Hit> OcclusalField::locate_in(
    const Buckets& b, const std::vector<Eigen::Vector2d>& xy, const std::vector<double>& z,
    const std::vector<std::array<std::uint32_t, 3>>& tris, const Eigen::Vector2d& p) {
    if (b.nx == 0) return std::nullopt;
    const int i = static_cast<int>(std::floor((p.x() - b.lo.x()) / b.cell));
    const int j = static_cast<int>(std::floor((p.y() - b.lo.y()) / b.cell));
    if (i < 0 || j < 0 || i >= b.nx || j >= b.ny) return std::nullopt;
    const std::size_t c = static_cast<std::size_t>(j * b.nx + i);
    std::optional<Hit> best;
    double best_z = -std::numeric_limits<double>::infinity();
    double best_margin = -std::numeric_limits<double>::infinity();
    for (std::uint32_t k = b.start[c]; k < b.start[c + 1]; ++k) {
        const std::uint32_t t = b.items[k];
        const auto& tv = tris[t];
        const Eigen::Vector2d &a = xy[tv[0]], &bb = xy[tv[1]], &cc = xy[tv[2]];
        const double area = orient2d(a, bb, cc);
        if (!(area > 0.0)) continue;
        const Eigen::Vector3d w(orient2d(p, bb, cc) / area, orient2d(a, p, cc) / area,
                                orient2d(a, bb, p) / area);
        const double m = w.minCoeff();
        if (m < -1e-10) continue;
        const double h = w[0] * z[tv[0]] + w[1] * z[tv[1]] + w[2] * z[tv[2]];
        // Prefer the highest surface; between triangles sharing the point (an edge or a corner)
        // the heights agree, and the one holding it most inside wins.
        if (!best || h > best_z + 1e-9 || (h > best_z - 1e-9 && m > best_margin)) {
            Hit hit;
            hit.triangle = t;
            hit.bary = w.cwiseMax(0.0);
            hit.bary /= hit.bary.sum();
            best = hit;
            best_z = std::max(best_z, h);
            best_margin = m;
        }
    }
    return best;
}

std::size_t untangle_small_folds(const std::vector<Eigen::Vector3d>& local, const MeshArrays& tooth,
                                 double min_z, double tolerance_mm,
                                 std::vector<Eigen::Vector2d>& xy) {
    const std::size_t nt = tooth.triangles.size();
    auto above = [&](std::uint32_t f) {
        const auto& t = tooth.triangles[f];
        return std::max({local[t[0]].z(), local[t[1]].z(), local[t[2]].z()}) >= min_z;
    };
    auto area3 = [&](std::uint32_t f) {
        const auto& t = tooth.triangles[f];
        return (local[t[1]] - local[t[0]]).cross(local[t[2]] - local[t[0]]).norm();
    };
    auto up = [&](std::uint32_t f) {
        const auto& t = tooth.triangles[f];
        const double nn = area3(f);
        return nn > 0.0 && orient2d(xy[t[0]], xy[t[1]], xy[t[2]]) >= kUpwardRatio * nn;
    };
    // Edge neighbours and vertex stars of the tooth (above min_z only: the folds that matter are
    // in the occlusal surface).
    std::unordered_map<std::uint64_t, std::uint32_t> half;
    std::vector<std::vector<std::uint32_t>> star(local.size());
    for (std::uint32_t f = 0; f < nt; ++f) {
        if (!above(f)) continue;
        const auto& t = tooth.triangles[f];
        for (int k = 0; k < 3; ++k) {
            half[edge_key(t[static_cast<std::size_t>(k)],
                          t[static_cast<std::size_t>((k + 1) % 3)])] = f;
            star[t[static_cast<std::size_t>(k)]].push_back(f);
        }
    }
    std::size_t moved = 0;
    for (int pass = 0; pass < 4; ++pass) {
        bool changed = false;
        for (std::uint32_t f = 0; f < nt; ++f) {
            if (!above(f) || up(f)) continue;
            const auto& t = tooth.triangles[f];
            // Only a fold inside the top sheet: every edge neighbour faces up.
            bool inside = true;
            for (int k = 0; k < 3 && inside; ++k) {
                auto it = half.find(edge_key(t[static_cast<std::size_t>((k + 1) % 3)],
                                             t[static_cast<std::size_t>(k)]));
                inside = it != half.end() && up(it->second);
            }
            if (!inside) continue;
            // The corner with the smallest move across its opposite edge (in the plane) to make
            // the triangle face up by kUpwardRatio with margin.
            const double nn = area3(f);
            int best = -1;
            double best_move = std::numeric_limits<double>::infinity();
            Eigen::Vector2d best_dir = Eigen::Vector2d::Zero();
            for (int k = 0; k < 3; ++k) {
                const std::uint32_t v = t[static_cast<std::size_t>(k)];
                const Eigen::Vector2d& a = xy[t[static_cast<std::size_t>((k + 1) % 3)]];
                const Eigen::Vector2d& b = xy[t[static_cast<std::size_t>((k + 2) % 3)]];
                const double len = (b - a).norm();
                if (!(len > 1e-9)) continue;
                const Eigen::Vector2d inward = Eigen::Vector2d(-(b - a).y(), (b - a).x()) / len;
                const double d = (xy[v] - a).dot(inward);  // > 0: the upward side of (a, b)
                const double target = 2.0 * kUpwardRatio * nn / len;
                const double move = target - d;
                if (move < best_move) {
                    best_move = move;
                    best = k;
                    best_dir = inward;
                }
            }
            if (best < 0 || !(best_move <= tolerance_mm)) continue;
            const std::uint32_t v = t[static_cast<std::size_t>(best)];
            const Eigen::Vector2d old = xy[v];
            std::vector<char> was_up;
            for (auto g : star[v]) was_up.push_back(up(g) ? 1 : 0);
            xy[v] = old + best_move * best_dir;
            bool ok = up(f);
            for (std::size_t i = 0; i < star[v].size() && ok; ++i)
                if (was_up[i] && !up(star[v][i])) ok = false;
            if (!ok) {
                xy[v] = old;
                continue;
            }
            ++moved;
            changed = true;
        }
        if (!changed) break;
    }
    return moved;
}

Result<OcclusalField> OcclusalField::build(const std::vector<Eigen::Vector3d>& local,
                                           const MeshArrays& tooth, double min_z) {
    // 1. Upward-facing candidates above min_z, counter-clockwise seen from +z, in the plane after
    // the tiny folds are untangled.
    std::vector<Eigen::Vector2d> all_xy(local.size());
    std::vector<double> all_z(local.size());
    for (std::size_t v = 0; v < local.size(); ++v) {
        all_xy[v] = local[v].head<2>();
        all_z[v] = local[v].z();
    }
    const std::size_t untangled =
        untangle_small_folds(local, tooth, min_z, kFoldToleranceMm, all_xy);
    std::vector<std::array<std::uint32_t, 3>> cand;
    std::vector<std::uint32_t> cand_id;
    double edge_sum = 0.0;
    std::size_t edge_n = 0;
    for (std::uint32_t f = 0; f < tooth.triangles.size(); ++f) {
        const auto& t = tooth.triangles[f];
        const Eigen::Vector3d &a = local[t[0]], &b = local[t[1]], &c = local[t[2]];
        if (std::max({a.z(), b.z(), c.z()}) < min_z) continue;
        const double nn = (b - a).cross(c - a).norm();
        // Nearly vertical triangles carry no height information and would make the bucket
        // query ill-conditioned: they stay out (they are the walls, never the occlusal cap).
        // Facing is judged in the (untangled) plane: n.z is twice the projected signed area.
        if (!(nn > 0.0) || orient2d(all_xy[t[0]], all_xy[t[1]], all_xy[t[2]]) < kUpwardRatio * nn)
            continue;
        cand.push_back(t);
        cand_id.push_back(f);
        edge_sum += (b - a).norm() + (c - b).norm() + (a - c).norm();
        edge_n += 3;
    }
    if (cand.empty())
        return make_error(ErrorCode::InvalidInput,
                          "preparation: the tooth has no surface facing occlusally along the axis "
                          "above the margin; check the axis direction (it must point occlusally)");
    OcclusalField field;
    field.untangled_vertices_ = untangled;
    field.mean_edge_ = edge_sum / static_cast<double>(edge_n);
    const double cell = std::clamp(1.5 * field.mean_edge_, 0.05, 2.0);

    // 2. Visible from above: the highest candidate over its own centroid.
    const Buckets cb = make_buckets(all_xy, cand, cell);
    std::vector<char> visible(cand.size(), 0);
    for (std::uint32_t k = 0; k < cand.size(); ++k) {
        const auto& t = cand[k];
        const Eigen::Vector2d c = (all_xy[t[0]] + all_xy[t[1]] + all_xy[t[2]]) / 3.0;
        const auto hit = locate_in(cb, all_xy, all_z, cand, c);
        visible[k] = hit && hit->triangle == k;
    }

    // 3. Compact the visible set; adjacency across shared edges.
    std::unordered_map<std::uint32_t, std::uint32_t> vmap;
    for (std::uint32_t k = 0; k < cand.size(); ++k) {
        if (!visible[k]) continue;
        std::array<std::uint32_t, 3> t{};
        for (int i = 0; i < 3; ++i) {
            const std::uint32_t v = cand[k][static_cast<std::size_t>(i)];
            auto [it, fresh] = vmap.emplace(v, static_cast<std::uint32_t>(field.xy_.size()));
            if (fresh) {
                field.xy_.push_back(all_xy[v]);
                field.z_.push_back(all_z[v]);
                field.tooth_vertex_.push_back(v);
            }
            t[static_cast<std::size_t>(i)] = it->second;
        }
        field.triangles_.push_back(t);
        field.tooth_triangle_.push_back(cand_id[k]);
    }
    field.neighbours_.assign(field.triangles_.size(), {-1, -1, -1});
    std::unordered_map<std::uint64_t, std::pair<std::uint32_t, int>> half;
    half.reserve(field.triangles_.size() * 3);
    for (std::uint32_t t = 0; t < field.triangles_.size(); ++t)
        for (int k = 0; k < 3; ++k)
            half[edge_key(field.triangles_[t][static_cast<std::size_t>(k)],
                          field.triangles_[t][static_cast<std::size_t>((k + 1) % 3)])] = {t, k};
    for (std::uint32_t t = 0; t < field.triangles_.size(); ++t)
        for (int k = 0; k < 3; ++k) {
            auto it = half.find(edge_key(field.triangles_[t][static_cast<std::size_t>((k + 1) % 3)],
                                         field.triangles_[t][static_cast<std::size_t>(k)]));
            if (it != half.end())
                field.neighbours_[t][static_cast<std::size_t>(k)] =
                    static_cast<std::int32_t>(it->second.first);
        }
    field.buckets_ = make_buckets(field.xy_, field.triangles_, cell);

    // 4. The smoothing grid: a node every half edge, heights from the surface, nodes outside
    // the surface filled from their nearest filled neighbour (so the Gaussian near the rim sees
    // a plausible continuation instead of a cliff).
    Eigen::Vector2d lo = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity());
    Eigen::Vector2d hi = -lo;
    for (const auto& p : field.xy_) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
    }
    field.grid_h_ = std::clamp(0.5 * field.mean_edge_, 0.02, 0.25);
    const double pad = 4.0 * field.grid_h_;
    field.grid_lo_ = lo - Eigen::Vector2d::Constant(pad);
    field.grid_nx_ = static_cast<int>(std::ceil((hi.x() - lo.x() + 2 * pad) / field.grid_h_)) + 1;
    field.grid_ny_ = static_cast<int>(std::ceil((hi.y() - lo.y() + 2 * pad) / field.grid_h_)) + 1;
    const std::size_t nn =
        static_cast<std::size_t>(field.grid_nx_) * static_cast<std::size_t>(field.grid_ny_);
    field.grid_z_.assign(nn, 0.0);
    std::vector<char> known(nn, 0);
    std::vector<std::size_t> frontier;
    for (int j = 0; j < field.grid_ny_; ++j)
        for (int i = 0; i < field.grid_nx_; ++i) {
            const Eigen::Vector2d p = field.grid_lo_ + field.grid_h_ * Eigen::Vector2d(i, j);
            const auto hit = field.locate(p);
            if (!hit) continue;
            const std::size_t c = static_cast<std::size_t>(j) * field.grid_nx_ + i;
            field.grid_z_[c] = field.height(*hit, field.z_);
            known[c] = 1;
            frontier.push_back(c);
        }
    while (!frontier.empty()) {
        std::vector<std::size_t> next;
        for (std::size_t c : frontier) {
            const int i = static_cast<int>(c % field.grid_nx_),
                      j = static_cast<int>(c / field.grid_nx_);
            const int di[4] = {1, -1, 0, 0}, dj[4] = {0, 0, 1, -1};
            for (int k = 0; k < 4; ++k) {
                const int a = i + di[k], b = j + dj[k];
                if (a < 0 || b < 0 || a >= field.grid_nx_ || b >= field.grid_ny_) continue;
                const std::size_t d = static_cast<std::size_t>(b) * field.grid_nx_ + a;
                if (known[d]) continue;
                known[d] = 1;
                field.grid_z_[d] = field.grid_z_[c];
                next.push_back(d);
            }
        }
        frontier.swap(next);
    }
    return field;
}

std::optional<OcclusalField::Hit> OcclusalField::locate(const Eigen::Vector2d& xy) const {
    return locate_in(buckets_, xy_, z_, triangles_, xy);
}

std::optional<OcclusalField::Hit> OcclusalField::locate(const Eigen::Vector2d& p,
                                                        std::uint32_t hint) const {
    // The visible top surface does not overlap itself, so the triangle holding p is the answer;
    // walk towards p across the edge it lies beyond.
    std::uint32_t t = hint;
    for (int step = 0; step < 12 && t < triangles_.size(); ++step) {
        const auto& tv = triangles_[t];
        const Eigen::Vector2d &a = xy_[tv[0]], &b = xy_[tv[1]], &c = xy_[tv[2]];
        const double area = orient2d(a, b, c);
        if (!(area > 0.0)) break;
        const Eigen::Vector3d w(orient2d(p, b, c) / area, orient2d(a, p, c) / area,
                                orient2d(a, b, p) / area);
        int k_min = 0;
        for (int k = 1; k < 3; ++k)
            if (w[k] < w[k_min]) k_min = k;
        if (w[k_min] >= -1e-12) {
            Hit hit;
            hit.triangle = t;
            hit.bary = w.cwiseMax(0.0);
            hit.bary /= hit.bary.sum();
            return hit;
        }
        // Beyond the edge opposite corner k_min: edge (k_min + 1, k_min + 2).
        const std::int32_t nb = neighbours_[t][static_cast<std::size_t>((k_min + 1) % 3)];
        if (nb < 0) break;
        t = static_cast<std::uint32_t>(nb);
    }
    return locate(p);
}

Eigen::Vector2d OcclusalField::gradient(std::uint32_t t, const std::vector<double>& z) const {
    const auto& tv = triangles_[t];
    const Eigen::Vector2d e1 = xy_[tv[1]] - xy_[tv[0]], e2 = xy_[tv[2]] - xy_[tv[0]];
    const double dz1 = z[tv[1]] - z[tv[0]], dz2 = z[tv[2]] - z[tv[0]];
    const double det = cross2(e1, e2);
    if (!(std::abs(det) > 0.0)) return Eigen::Vector2d::Zero();
    // Solve [e1ᵀ; e2ᵀ] g = [dz1; dz2].
    return Eigen::Vector2d((dz1 * e2.y() - dz2 * e1.y()) / det,
                           (e1.x() * dz2 - e2.x() * dz1) / det);
}

std::vector<double> OcclusalField::smoothing_offsets(double sigma_mm) const {
    std::vector<double> out(xy_.size(), 0.0);
    if (!(sigma_mm > 0.0) || grid_nx_ == 0) return out;
    const int radius = std::max(1, static_cast<int>(std::ceil(3.0 * sigma_mm / grid_h_)));
    std::vector<double> kernel(static_cast<std::size_t>(2 * radius + 1));
    double ksum = 0.0;
    for (int k = -radius; k <= radius; ++k) {
        const double x = k * grid_h_ / sigma_mm;
        kernel[static_cast<std::size_t>(k + radius)] = std::exp(-0.5 * x * x);
        ksum += kernel[static_cast<std::size_t>(k + radius)];
    }
    for (double& k : kernel) k /= ksum;
    const int nx = grid_nx_, ny = grid_ny_;
    std::vector<double> tmp(grid_z_.size()), sm(grid_z_.size());
    for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
            double s = 0.0;
            for (int k = -radius; k <= radius; ++k) {
                const int a = std::clamp(i + k, 0, nx - 1);
                s += kernel[static_cast<std::size_t>(k + radius)] *
                     grid_z_[static_cast<std::size_t>(j) * nx + a];
            }
            tmp[static_cast<std::size_t>(j) * nx + i] = s;
        }
    for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
            double s = 0.0;
            for (int k = -radius; k <= radius; ++k) {
                const int b = std::clamp(j + k, 0, ny - 1);
                s += kernel[static_cast<std::size_t>(k + radius)] *
                     tmp[static_cast<std::size_t>(b) * nx + i];
            }
            sm[static_cast<std::size_t>(j) * nx + i] = s;
        }
    for (std::size_t v = 0; v < xy_.size(); ++v) {
        const Eigen::Vector2d g = (xy_[v] - grid_lo_) / grid_h_;
        const int i = std::clamp(static_cast<int>(std::floor(g.x())), 0, nx - 2);
        const int j = std::clamp(static_cast<int>(std::floor(g.y())), 0, ny - 2);
        const double u = std::clamp(g.x() - i, 0.0, 1.0), w = std::clamp(g.y() - j, 0.0, 1.0);
        auto at = [&](int a, int b) { return sm[static_cast<std::size_t>(b) * nx + a]; };
        const double s = (1 - u) * (1 - w) * at(i, j) + u * (1 - w) * at(i + 1, j) +
                         (1 - u) * w * at(i, j + 1) + u * w * at(i + 1, j + 1);
        out[v] = s - z_[v];
    }
    return out;
}

}  // namespace crownprep::geo::prep_detail

#include "geometry/volume/iso_surface.h"

// [SECTION] case table: generated once from the per-face rule (see the header)
// [SECTION] bit rows: packing, edge masks, ranks
// [SECTION] the four passes
// [SECTION] public entry points

#include <Eigen/LU>

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <cmath>
#include <limits>
#include <string>
#include <thread>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace crownprep::geo {

namespace {

// ---------------------------------------------------------------------------------------------
// [SECTION] case table
// ---------------------------------------------------------------------------------------------
// Corner c of a cell sits at (c & 1, (c >> 1) & 1, (c >> 2) & 1). Edges: 0..3 along x at
// (y, z) = (e & 1, e >> 1); 4..7 along y at (x, z); 8..11 along z at (x, y). Case bit c is set
// when corner c is at or above the iso-value.

struct CaseTable {
    std::array<std::uint8_t, 256> num_triangles{};
    std::array<std::array<std::array<std::int8_t, 3>, 10>, 256> triangles{};  // edge indices
    bool ok = true;  // every loop found a triangulation without in-face diagonals
};

constexpr std::array<int, 2> edge_corners(int e) {
    if (e < 4) {
        const int a = 2 * (e & 1) + 4 * (e >> 1);
        return {a, a + 1};
    }
    if (e < 8) {
        const int a = ((e - 4) & 1) + 4 * ((e - 4) >> 1);
        return {a, a + 2};
    }
    const int a = ((e - 8) & 1) + 2 * ((e - 8) >> 1);
    return {a, a + 4};
}

constexpr int edge_between(int a, int b) {
    for (int e = 0; e < 12; ++e) {
        const auto c = edge_corners(e);
        if ((c[0] == a && c[1] == b) || (c[0] == b && c[1] == a)) return e;
    }
    return -1;
}

CaseTable build_case_table() {
    CaseTable table;
    // The six faces, corners counter-clockwise seen from outside the cell.
    std::array<std::array<int, 4>, 6> faces{};
    for (int axis = 0; axis < 3; ++axis) {
        const int u = (axis + 1) % 3, v = (axis + 2) % 3;  // (u, v, axis) right-handed
        for (int side = 0; side < 2; ++side) {
            const std::array<std::array<int, 2>, 4> uv =
                side == 1 ? std::array<std::array<int, 2>, 4>{{{0, 0}, {1, 0}, {1, 1}, {0, 1}}}
                          : std::array<std::array<int, 2>, 4>{{{0, 0}, {0, 1}, {1, 1}, {1, 0}}};
            for (int q = 0; q < 4; ++q)
                faces[2 * axis + side][q] = (side << axis) | (uv[q][0] << u) | (uv[q][1] << v);
        }
    }
    std::array<std::array<bool, 12>, 6> face_edges{};  // face_edges[f][e]: edge e bounds face f
    for (std::size_t f = 0; f < 6; ++f)
        for (int q = 0; q < 4; ++q) face_edges[f][std::size_t(edge_between(faces[f][q], faces[f][(q + 1) % 4]))] = true;
    for (int cs = 0; cs < 256; ++cs) {
        // succ[e]: the next crossed edge along the iso-line loop on the cell's surface, traversed
        // with the inside corners on the left (seen from outside the cell).
        std::array<int, 12> succ;
        succ.fill(-1);
        for (const auto& f : faces) {
            std::array<bool, 4> in{};
            std::array<int, 4> fe{};
            for (int q = 0; q < 4; ++q) {
                in[q] = (cs >> f[q]) & 1;
                fe[q] = edge_between(f[q], f[(q + 1) % 4]);
            }
            int starts[2], ends[2], ns = 0, ne = 0;
            for (int q = 0; q < 4; ++q) {
                if (in[q] && !in[(q + 1) % 4]) starts[ns++] = q;
                if (!in[q] && in[(q + 1) % 4]) ends[ne++] = q;
            }
            if (ns == 1) {
                succ[fe[starts[0]]] = fe[ends[0]];
            } else if (ns == 2) {
                // Ambiguous face: separate the inside corners. The line leaving past corner q
                // returns on the edge just before it.
                for (int s = 0; s < 2; ++s) succ[fe[starts[s]]] = fe[(starts[s] + 3) % 4];
            }
        }
        std::array<bool, 12> done{};
        int nt = 0;
        for (int e0 = 0; e0 < 12; ++e0) {
            if (succ[e0] < 0 || done[e0]) continue;
            int loop[12], n = 0;
            for (int e = e0; !done[e]; e = succ[e]) {
                done[e] = true;
                loop[n++] = e;
            }
            // Triangulate the loop. It runs counter-clockwise around the inside seen from outside
            // the cell, so a triangle (i, k, j), i < k < j, in loop order faces the inside; it is
            // emitted as (i, j, k), facing the outside (values < iso). A loop can cross one
            // ambiguous face twice; a diagonal between two of its vertices on that face would lie
            // in the face, where the neighbouring cell may draw the same one: a non-manifold edge.
            // So such diagonals are forbidden, and a triangulation without them is chosen by
            // dynamic programming over the polygon (a plain fan is not always one).
            auto allowed = [&](int a, int b) {
                if (b - a == 1 || (a == 0 && b == n - 1)) return true;
                for (const auto& fm : face_edges)
                    if (fm[std::size_t(loop[a])] && fm[std::size_t(loop[b])]) return false;
                return true;
            };
            bool can[12][12] = {};
            int pick[12][12] = {};
            for (int len = 1; len < n; ++len)
                for (int a = 0; a + len < n; ++a) {
                    const int b = a + len;
                    if (len < 2) {
                        can[a][b] = true;
                        continue;
                    }
                    for (int k = a + 1; k < b && !can[a][b]; ++k)
                        if (allowed(a, k) && allowed(k, b) && can[a][k] && can[k][b]) {
                            can[a][b] = true;
                            pick[a][b] = k;
                        }
                }
            if (!can[0][n - 1]) table.ok = false;
            int stack[24][2], top = 0;
            stack[top][0] = 0;
            stack[top++][1] = n - 1;
            while (top > 0) {
                --top;
                const int a = stack[top][0], b = stack[top][1];
                if (b - a < 2) continue;
                const int k = pick[a][b];
                table.triangles[cs][std::size_t(nt++)] = {std::int8_t(loop[a]), std::int8_t(loop[b]),
                                                          std::int8_t(loop[k])};
                stack[top][0] = a;
                stack[top++][1] = k;
                stack[top][0] = k;
                stack[top++][1] = b;
            }
        }
        table.num_triangles[cs] = std::uint8_t(nt);
    }
    return table;
}

const CaseTable& case_table() {
    static const CaseTable table = build_case_table();
    return table;
}

// ---------------------------------------------------------------------------------------------
// [SECTION] bit rows
// ---------------------------------------------------------------------------------------------

/// Sets bit i of dst (n bits, dst zeroed by the caller) when src[i] is inside.
template <class T>
struct Classifier;

template <>
struct Classifier<std::int16_t> {
    int threshold;  // inside: v >= threshold (int), in [-32767, 32768]
    bool all_inside = false;
    explicit Classifier(double iso) {
        const double c = std::ceil(iso);
        all_inside = c <= -32768.0;
        threshold = int(std::clamp(c, -32767.0, 32768.0));
    }
    bool inside(std::int16_t v) const { return all_inside || int(v) >= threshold; }
    void pack(const std::int16_t* src, int n, std::uint64_t* dst) const {
        if (all_inside) {
            for (int i = 0; i < n; ++i) dst[i >> 6] |= std::uint64_t{1} << (i & 63);
            return;
        }
        if (threshold > 32767) return;
        int i = 0;
#if defined(__SSE2__)
        const __m128i t = _mm_set1_epi16(std::int16_t(threshold - 1));
        for (; i + 64 <= n; i += 64) {
            std::uint64_t word = 0;
            for (int part = 0; part < 4; ++part) {
                const __m128i a = _mm_loadu_si128(reinterpret_cast<const __m128i*>(src + i + 16 * part));
                const __m128i b = _mm_loadu_si128(reinterpret_cast<const __m128i*>(src + i + 16 * part + 8));
                const __m128i m = _mm_packs_epi16(_mm_cmpgt_epi16(a, t), _mm_cmpgt_epi16(b, t));
                word |= std::uint64_t(std::uint32_t(_mm_movemask_epi8(m)) & 0xFFFFu) << (16 * part);
            }
            dst[i >> 6] = word;
        }
#endif
        for (; i < n; ++i)
            if (int(src[i]) >= threshold) dst[i >> 6] |= std::uint64_t{1} << (i & 63);
    }
};

template <class T>
struct Classifier {
    double iso;
    explicit Classifier(double iso_value) : iso(iso_value) {}
    bool inside(T v) const { return double(v) >= iso; }
    void pack(const T* src, int n, std::uint64_t* dst) const {
        for (int w = 0; w * 64 < n; ++w) {
            const int end = std::min(n, w * 64 + 64);
            std::uint64_t word = 0;
            for (int i = w * 64; i < end; ++i) word |= std::uint64_t(double(src[i]) >= iso) << (i & 63);
            dst[w] = word;
        }
    }
};

inline int rank_below(const std::uint64_t* m, const std::uint32_t* prefix, int i) {
    const std::uint64_t below = (std::uint64_t{1} << (i & 63)) - 1;
    return int(prefix[i >> 6]) + std::popcount(m[i >> 6] & below);
}

/// Bits i and i+1 of a row (i + 1 < number of bits; the row has a word for it).
inline unsigned two_bits(const std::uint64_t* row, int i) {
    const int w = i >> 6, s = i & 63;
    std::uint64_t v = row[w] >> s;
    if (s == 63) v |= row[w + 1] << 1;
    return unsigned(v & 3u);
}

template <class F>
void parallel_ranges(int threads, const std::vector<int>& bounds, F&& fn) {
    // bounds has threads + 1 entries; range t is [bounds[t], bounds[t+1]).
    if (threads <= 1) {
        fn(bounds[0], bounds[1]);
        return;
    }
    std::vector<std::thread> pool;
    pool.reserve(std::size_t(threads - 1));
    for (int t = 1; t < threads; ++t) pool.emplace_back([&, t] { fn(bounds[t], bounds[t + 1]); });
    fn(bounds[0], bounds[1]);
    for (auto& th : pool) th.join();
}

std::vector<int> even_bounds(int threads, int n) {
    std::vector<int> b(std::size_t(threads) + 1);
    for (int t = 0; t <= threads; ++t) b[std::size_t(t)] = int(std::int64_t(n) * t / threads);
    return b;
}

// ---------------------------------------------------------------------------------------------
// [SECTION] the four passes
// ---------------------------------------------------------------------------------------------

template <class T>
class IsoExtractor {
public:
    IsoExtractor(const VoxelGrid& grid, const T* values, double iso, const IsoSurfaceOptions& opt,
                 const Progress& progress)
        : grid_(grid), values_(values), iso_(iso), classify_(iso), progress_(progress) {
        pad_ = opt.close_at_border ? 1 : 0;
        outside_ = std::min(opt.outside_value, iso - 1.0);
        if (!std::isfinite(outside_)) outside_ = iso - 1.0;
        for (int a = 0; a < 3; ++a) {
            n_[a] = grid.dims[a];
            L_[a] = grid.dims[a] + 2 * pad_;
        }
        W_ = (L_[0] + 63) / 64 + 1;  // +1: a spare zero word makes the shifted reads branch-free
        rows_ = std::size_t(L_[1]) * std::size_t(L_[2]);
        int th = opt.threads > 0 ? opt.threads : int(std::max(1u, std::thread::hardware_concurrency()));
        if (grid.num_voxels() < (std::size_t{1} << 20)) th = 1;
        threads_ = std::clamp(th, 1, std::max(1, L_[2] / 4));
        edge_valid_.assign(std::size_t(W_), 0);
        for (int i = 0; i + 1 < L_[0]; ++i) edge_valid_[std::size_t(i >> 6)] |= std::uint64_t{1} << (i & 63);
    }

    Result<MeshArrays> run() {
        MeshArrays out;
        if (L_[0] < 2 || L_[1] < 1 || L_[2] < 1) return out;
        bits_.assign(rows_ * std::size_t(W_), 0);
        progress_.report(0.0, "iso-surface: classify");
        pass_classify();
        if (cancelled_ || progress_.cancelled()) return cancelled();
        progress_.report(0.35, "iso-surface: count");
        count_x_.assign(rows_, 0);
        count_y_.assign(rows_, 0);
        count_z_.assign(rows_, 0);
        count_t_.assign(rows_, 0);
        pass_count();
        if (cancelled_ || progress_.cancelled()) return cancelled();
        // Pass 3: prefix sums.
        vbase_.resize(rows_ + 1);
        tbase_.resize(rows_ + 1);
        std::uint64_t nv = 0, nt = 0;
        for (std::size_t r = 0; r < rows_; ++r) {
            vbase_[r] = nv;
            tbase_[r] = nt;
            nv += std::uint64_t(count_x_[r]) + count_y_[r] + count_z_[r];
            nt += count_t_[r];
        }
        vbase_[rows_] = nv;
        tbase_[rows_] = nt;
        if (nv > std::numeric_limits<std::uint32_t>::max())
            return Error{ErrorCode::Unsupported, "iso-surface has " + std::to_string(nv) +
                                                     " vertices, more than 2^32-1; crop the volume or "
                                                     "lower its resolution"};
        if (nt == 0) return out;
        progress_.report(0.5, "iso-surface: generate");
        out.positions.resize(std::size_t(nv));
        out.triangles.resize(std::size_t(nt));
        positions_ = out.positions.data();
        triangles_ = out.triangles.data();
        pass_generate(nv + nt);
        if (cancelled_ || progress_.cancelled()) return cancelled();
        progress_.report(1.0, "iso-surface: done");
        return out;
    }

private:
    static Error cancelled() { return Error{ErrorCode::Cancelled, "iso-surface extraction cancelled"}; }

    const std::uint64_t* row_bits(int lj, int lk) const {
        return bits_.data() + (std::size_t(lk) * std::size_t(L_[1]) + std::size_t(lj)) * std::size_t(W_);
    }
    std::size_t row_index(int lj, int lk) const { return std::size_t(lk) * std::size_t(L_[1]) + std::size_t(lj); }

    /// Value at logical voxel (li, lj, lk); outside the real grid: outside_.
    double value(int li, int lj, int lk) const {
        const int i = li - pad_, j = lj - pad_, k = lk - pad_;
        if (i < 0 || j < 0 || k < 0 || i >= n_[0] || j >= n_[1] || k >= n_[2]) return outside_;
        return double(values_[std::size_t(i) + std::size_t(n_[0]) * (std::size_t(j) + std::size_t(n_[1]) * std::size_t(k))]);
    }

    void pass_classify() {
        parallel_ranges(threads_, even_bounds(threads_, L_[2]), [&](int k0, int k1) {
            std::vector<std::uint64_t> tmp(std::size_t(W_) + 1);
            for (int lk = k0; lk < k1; ++lk) {
                const int k = lk - pad_;
                if (k < 0 || k >= n_[2]) continue;
                if ((lk & 15) == 0 && progress_.cancelled()) {
                    cancelled_ = true;
                    return;
                }
                for (int j = 0; j < n_[1]; ++j) {
                    const T* src = values_ + std::size_t(n_[0]) * (std::size_t(j) + std::size_t(n_[1]) * std::size_t(k));
                    std::uint64_t* dst = bits_.data() + row_index(j + pad_, lk) * std::size_t(W_);
                    if (pad_ == 0) {
                        classify_.pack(src, n_[0], dst);
                    } else {
                        std::fill(tmp.begin(), tmp.end(), 0);
                        classify_.pack(src, n_[0], tmp.data());
                        std::uint64_t carry = 0;
                        for (int w = 0; w < W_; ++w) {
                            dst[w] = (tmp[std::size_t(w)] << 1) | carry;
                            carry = tmp[std::size_t(w)] >> 63;
                        }
                    }
                }
            }
        });
    }

    /// Crossed-edge masks of row (lj, lk): x (bit i: edge i..i+1), y (to lj+1), z (to lk+1).
    void edge_masks(int lj, int lk, std::uint64_t* X, std::uint64_t* Y, std::uint64_t* Z) const {
        const std::uint64_t* b = row_bits(lj, lk);
        for (int w = 0; w + 1 < W_; ++w) X[w] = (b[w] ^ ((b[w] >> 1) | (b[w + 1] << 63))) & edge_valid_[std::size_t(w)];
        X[W_ - 1] = 0;
        if (Y) {
            if (lj + 1 < L_[1]) {
                const std::uint64_t* c = row_bits(lj + 1, lk);
                for (int w = 0; w < W_; ++w) Y[w] = b[w] ^ c[w];
            } else {
                std::fill(Y, Y + W_, 0);
            }
        }
        if (Z) {
            if (lk + 1 < L_[2]) {
                const std::uint64_t* c = row_bits(lj, lk + 1);
                for (int w = 0; w < W_; ++w) Z[w] = b[w] ^ c[w];
            } else {
                std::fill(Z, Z + W_, 0);
            }
        }
    }

    /// Active-cell mask of cell row (lj, lk) (\pre lj + 1 < L_[1], lk + 1 < L_[2]); returns
    /// false when no cell is active.
    bool active_cells(int lj, int lk, std::uint64_t* A) const {
        const std::uint64_t *b00 = row_bits(lj, lk), *b10 = row_bits(lj + 1, lk), *b01 = row_bits(lj, lk + 1),
                            *b11 = row_bits(lj + 1, lk + 1);
        std::uint64_t any = 0;
        for (int w = 0; w + 1 < W_; ++w) {
            const std::uint64_t o = b00[w] | b10[w] | b01[w] | b11[w];
            const std::uint64_t a = b00[w] & b10[w] & b01[w] & b11[w];
            const std::uint64_t o1 = b00[w + 1] | b10[w + 1] | b01[w + 1] | b11[w + 1];
            const std::uint64_t a1 = b00[w + 1] & b10[w + 1] & b01[w + 1] & b11[w + 1];
            const std::uint64_t os = (o >> 1) | (o1 << 63), as = (a >> 1) | (a1 << 63);
            A[w] = (o | os) & ~(a & as) & edge_valid_[std::size_t(w)];
            any |= A[w];
        }
        A[W_ - 1] = 0;
        return any != 0;
    }

    unsigned cell_case(int lj, int lk, int i) const {
        return two_bits(row_bits(lj, lk), i) | (two_bits(row_bits(lj + 1, lk), i) << 2) |
               (two_bits(row_bits(lj, lk + 1), i) << 4) | (two_bits(row_bits(lj + 1, lk + 1), i) << 6);
    }

    void pass_count() {
        const CaseTable& table = case_table();
        parallel_ranges(threads_, even_bounds(threads_, L_[2]), [&](int k0, int k1) {
            const std::size_t WW = std::size_t(W_);
            std::vector<std::uint64_t> X(WW), Y(WW), Z(WW), A(WW);
            for (int lk = k0; lk < k1; ++lk) {
                if ((lk & 15) == 0 && progress_.cancelled()) {
                    cancelled_ = true;
                    return;
                }
                for (int lj = 0; lj < L_[1]; ++lj) {
                    const std::size_t r = row_index(lj, lk);
                    edge_masks(lj, lk, X.data(), Y.data(), Z.data());
                    int cx = 0, cy = 0, cz = 0;
                    for (int w = 0; w < W_; ++w) {
                        cx += std::popcount(X[std::size_t(w)]);
                        cy += std::popcount(Y[std::size_t(w)]);
                        cz += std::popcount(Z[std::size_t(w)]);
                    }
                    count_x_[r] = std::uint32_t(cx);
                    count_y_[r] = std::uint32_t(cy);
                    count_z_[r] = std::uint32_t(cz);
                    if (lj + 1 >= L_[1] || lk + 1 >= L_[2]) continue;
                    if (cx + cy + cz == 0 && count_row_quiet(lj, lk)) continue;
                    if (!active_cells(lj, lk, A.data())) continue;
                    std::uint32_t nt = 0;
                    for (int w = 0; w < W_; ++w)
                        for (std::uint64_t m = A[std::size_t(w)]; m; m &= m - 1) {
                            const int i = w * 64 + std::countr_zero(m);
                            nt += table.num_triangles[cell_case(lj, lk, i)];
                        }
                    count_t_[r] = nt;
                }
            }
        });
    }

    /// True when rows (lj+1, lk), (lj, lk+1), (lj+1, lk+1) cannot add active cells to a row
    /// without own crossings: they equal row (lj, lk) (a cheap early out for empty space).
    bool count_row_quiet(int lj, int lk) const {
        const std::uint64_t *b00 = row_bits(lj, lk), *b10 = row_bits(lj + 1, lk), *b01 = row_bits(lj, lk + 1),
                            *b11 = row_bits(lj + 1, lk + 1);
        std::uint64_t d = 0;
        for (int w = 0; w < W_; ++w) d |= (b00[w] ^ b11[w]) | (b00[w] ^ b10[w]) | (b00[w] ^ b01[w]);
        return d == 0;
    }

    void pass_generate(std::uint64_t total_work) {
        // Split rows so that each thread writes about the same number of vertices + triangles
        // (the object sits in a few slices; an even split by slices would leave threads idle).
        std::vector<int> bounds(std::size_t(threads_) + 1, 0);
        bounds[std::size_t(threads_)] = L_[2];
        for (int t = 1; t < threads_; ++t) {
            const std::uint64_t goal = total_work * std::uint64_t(t) / std::uint64_t(threads_);
            int lo = bounds[std::size_t(t - 1)], hi = L_[2];
            while (lo < hi) {  // first slice whose start has at least `goal` work before it
                const int mid = (lo + hi) / 2;
                const std::size_t r = row_index(0, mid);
                if (vbase_[r] + tbase_[r] < goal) lo = mid + 1;
                else hi = mid;
            }
            bounds[std::size_t(t)] = lo;
        }
        const CaseTable& table = case_table();
        const Eigen::Matrix3d M = grid_.direction * grid_.spacing_mm.asDiagonal();
        const Eigen::Vector3d O = grid_.origin_mm - M * Eigen::Vector3d::Constant(double(pad_));
        const bool flip = M.determinant() < 0;
        parallel_ranges(threads_, bounds, [&](int k0, int k1) {
            const std::size_t W = std::size_t(W_);
            // Row slots: 0 = (j, k), 1 = (j+1, k), 2 = (j, k+1), 3 = (j+1, k+1).
            std::vector<std::uint64_t> X(4 * W), Y(2 * W), Z(2 * W), A(W);
            std::vector<std::uint32_t> PX(4 * W), PY(2 * W), PZ(2 * W);
            auto prefix = [&](const std::uint64_t* m, std::uint32_t* p) {
                std::uint32_t s = 0;
                for (std::size_t w = 0; w < W; ++w) {
                    p[w] = s;
                    s += std::uint32_t(std::popcount(m[w]));
                }
            };
            constexpr double kEps = 1e-3;
            auto lerp_t = [&](double v0, double v1) {
                return std::clamp((iso_ - v0) / (v1 - v0), kEps, 1.0 - kEps);
            };
            for (int lk = k0; lk < k1; ++lk) {
                if ((lk & 7) == 0 && progress_.cancelled()) {
                    cancelled_ = true;
                    return;
                }
                for (int lj = 0; lj < L_[1]; ++lj) {
                    const std::size_t r = row_index(lj, lk);
                    const bool has_verts = count_x_[r] + count_y_[r] + count_z_[r] != 0;
                    const bool has_tris = count_t_[r] != 0;
                    if (!has_verts && !has_tris) continue;
                    // Vertices owned by this row: its crossed x, then y, then z edges.
                    edge_masks(lj, lk, X.data(), Y.data(), Z.data());
                    if (has_verts) {
                        std::uint64_t id = vbase_[r];
                        for (std::size_t w = 0; w < W; ++w)
                            for (std::uint64_t m = X[w]; m; m &= m - 1) {
                                const int i = int(w * 64) + std::countr_zero(m);
                                const double t = lerp_t(value(i, lj, lk), value(i + 1, lj, lk));
                                positions_[id++] = O + M * Eigen::Vector3d(i + t, lj, lk);
                            }
                        for (std::size_t w = 0; w < W; ++w)
                            for (std::uint64_t m = Y[w]; m; m &= m - 1) {
                                const int i = int(w * 64) + std::countr_zero(m);
                                const double t = lerp_t(value(i, lj, lk), value(i, lj + 1, lk));
                                positions_[id++] = O + M * Eigen::Vector3d(i, lj + t, lk);
                            }
                        for (std::size_t w = 0; w < W; ++w)
                            for (std::uint64_t m = Z[w]; m; m &= m - 1) {
                                const int i = int(w * 64) + std::countr_zero(m);
                                const double t = lerp_t(value(i, lj, lk), value(i, lj, lk + 1));
                                positions_[id++] = O + M * Eigen::Vector3d(i, lj, lk + t);
                            }
                    }
                    if (!has_tris) continue;
                    // Triangles of cell row (lj, lk): ranks of the crossed edges in the 4 rows.
                    const std::size_t rr[4] = {r, row_index(lj + 1, lk), row_index(lj, lk + 1),
                                               row_index(lj + 1, lk + 1)};
                    // Slot 0 of X, Y, Z is row (lj, lk), computed above.
                    edge_masks(lj + 1, lk, X.data() + W, nullptr, Z.data() + W);
                    edge_masks(lj, lk + 1, X.data() + 2 * W, Y.data() + W, nullptr);
                    edge_masks(lj + 1, lk + 1, X.data() + 3 * W, nullptr, nullptr);
                    for (int s = 0; s < 4; ++s) prefix(X.data() + s * W, PX.data() + s * W);
                    for (int s = 0; s < 2; ++s) {
                        prefix(Y.data() + s * W, PY.data() + s * W);
                        prefix(Z.data() + s * W, PZ.data() + s * W);
                    }
                    // Base ids of each edge family in each slot.
                    const std::uint64_t bx[4] = {vbase_[rr[0]], vbase_[rr[1]], vbase_[rr[2]], vbase_[rr[3]]};
                    const std::uint64_t by[2] = {vbase_[rr[0]] + count_x_[rr[0]], vbase_[rr[2]] + count_x_[rr[2]]};
                    const std::uint64_t bz[2] = {vbase_[rr[0]] + count_x_[rr[0]] + count_y_[rr[0]],
                                                 vbase_[rr[1]] + count_x_[rr[1]] + count_y_[rr[1]]};
                    active_cells(lj, lk, A.data());
                    std::uint64_t tid = tbase_[r];
                    for (std::size_t w = 0; w < W; ++w)
                        for (std::uint64_t m = A[w]; m; m &= m - 1) {
                            const int i = int(w * 64) + std::countr_zero(m);
                            const unsigned cs = cell_case(lj, lk, i);
                            const int ntri = table.num_triangles[cs];
                            auto edge_id = [&](int e) -> std::uint32_t {
                                if (e < 4) {
                                    const std::size_t s = std::size_t(e);  // slot = y + 2z
                                    return std::uint32_t(bx[s] + std::uint64_t(rank_below(X.data() + s * W, PX.data() + s * W, i)));
                                }
                                if (e < 8) {
                                    const int x = (e - 4) & 1;
                                    const std::size_t s = std::size_t((e - 4) >> 1);  // z
                                    return std::uint32_t(by[s] + std::uint64_t(rank_below(Y.data() + s * W, PY.data() + s * W, i + x)));
                                }
                                const int x = (e - 8) & 1;
                                const std::size_t s = std::size_t((e - 8) >> 1);  // y
                                return std::uint32_t(bz[s] + std::uint64_t(rank_below(Z.data() + s * W, PZ.data() + s * W, i + x)));
                            };
                            for (int q = 0; q < ntri; ++q) {
                                const auto& tri = table.triangles[cs][std::size_t(q)];
                                const std::uint32_t a = edge_id(tri[0]), b = edge_id(tri[1]), c = edge_id(tri[2]);
                                triangles_[tid++] = flip ? std::array<std::uint32_t, 3>{a, c, b}
                                                         : std::array<std::uint32_t, 3>{a, b, c};
                            }
                        }
                }
            }
        });
    }

    VoxelGrid grid_;
    const T* values_;
    double iso_;
    Classifier<T> classify_;
    const Progress& progress_;
    int pad_ = 1;
    double outside_ = -1000.0;
    int n_[3]{}, L_[3]{};
    int W_ = 1;
    std::size_t rows_ = 0;
    int threads_ = 1;
    std::vector<std::uint64_t> edge_valid_;
    std::vector<std::uint64_t> bits_;
    std::vector<std::uint32_t> count_x_, count_y_, count_z_, count_t_;
    std::vector<std::uint64_t> vbase_, tbase_;
    Eigen::Vector3d* positions_ = nullptr;
    std::array<std::uint32_t, 3>* triangles_ = nullptr;
    std::atomic<bool> cancelled_{false};
};

template <class T>
Result<MeshArrays> extract_any(const VoxelGrid& grid, const T* values, std::size_t count, double iso,
                               const IsoSurfaceOptions& options, const Progress& progress) {
    if (auto ok = validate_grid(grid); !ok) return ok.error();
    if (count != grid.num_voxels())
        return Error{ErrorCode::InvalidInput, "iso-surface: " + std::to_string(count) + " samples for a grid of " +
                                                  std::to_string(grid.num_voxels()) + " voxels"};
    if (!std::isfinite(iso)) return Error{ErrorCode::InvalidInput, "iso-surface: the iso-value is not finite"};
    if (progress.cancelled()) return Error{ErrorCode::Cancelled, "iso-surface extraction cancelled"};
    if (!case_table().ok) return Error{ErrorCode::Internal, "iso-surface: case table has an untriangulable loop"};
    IsoExtractor<T> extractor(grid, values, iso, options, progress);
    return extractor.run();
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// [SECTION] public entry points
// ---------------------------------------------------------------------------------------------

Result<MeshArrays> extract_iso_surface(const Volume& volume, double iso_hu, const IsoSurfaceOptions& options,
                                       const Progress& progress) {
    if (auto ok = validate_volume(volume); !ok) return ok.error();
    return extract_any(volume.grid(), volume.hu.data(), volume.hu.size(), iso_hu, options, progress);
}

Result<MeshArrays> extract_iso_surface(const VoxelGrid& grid, std::span<const float> values, double iso,
                                       const IsoSurfaceOptions& options, const Progress& progress) {
    return extract_any(grid, values.data(), values.size(), iso, options, progress);
}

Result<MeshArrays> extract_iso_surface(const VoxelGrid& grid, std::span<const std::uint8_t> values, double iso,
                                       const IsoSurfaceOptions& options, const Progress& progress) {
    return extract_any(grid, values.data(), values.size(), iso, options, progress);
}

}  // namespace crownprep::geo

// Vertex welding for corner soups (STL) and split-vertex soups (glTF): an open-addressing hash
// table keyed on the exact float bits (or on grid cells when a tolerance is given). One pass,
// no sorting: a 1M-triangle STL welds in tens of milliseconds.

#include <cmath>
#include <cstring>
#include <unordered_map>

#include "geometry/io/mesh_io_detail.h"

namespace crownprep::geo::io_detail {
namespace {

using Key = std::array<std::int64_t, 3>;

std::uint64_t mix(std::uint64_t h) {
    h ^= h >> 33;
    h *= 0xff51afd7ed558ccdULL;
    h ^= h >> 33;
    h *= 0xc4ceb9fe1a85ec53ULL;
    h ^= h >> 33;
    return h;
}

std::uint64_t hash_key(const Key& k) {
    return mix(static_cast<std::uint64_t>(k[0]) * 0x9E3779B97F4A7C15ULL ^
               mix(static_cast<std::uint64_t>(k[1]) + 0x632BE59BD9B4E019ULL) ^
               (static_cast<std::uint64_t>(k[2]) << 1));
}

/// Maps keys to dense ids; grows at load 1/2.
class KeyTable {
  public:
    explicit KeyTable(std::size_t expected) {
        std::size_t cap = 1024;
        while (cap < 2 * expected) cap <<= 1;
        slots_.assign(cap, kEmpty);
    }
    /// Id of `k`, inserting it with id keys_.size() when new; `inserted` tells which.
    std::uint32_t find_or_insert(const Key& k, bool& inserted) {
        if (2 * (keys_.size() + 1) > slots_.size()) grow();
        std::size_t mask = slots_.size() - 1;
        for (std::size_t i = hash_key(k) & mask;; i = (i + 1) & mask) {
            const std::uint32_t s = slots_[i];
            if (s == kEmpty) {
                slots_[i] = static_cast<std::uint32_t>(keys_.size());
                keys_.push_back(k);
                inserted = true;
                return slots_[i];
            }
            if (keys_[s] == k) {
                inserted = false;
                return s;
            }
        }
    }

  private:
    static constexpr std::uint32_t kEmpty = 0xffffffffu;
    void grow() {
        std::vector<std::uint32_t> bigger(slots_.size() * 2, kEmpty);
        const std::size_t mask = bigger.size() - 1;
        for (std::uint32_t id = 0; id < keys_.size(); ++id) {
            std::size_t i = hash_key(keys_[id]) & mask;
            while (bigger[i] != kEmpty) i = (i + 1) & mask;
            bigger[i] = id;
        }
        slots_.swap(bigger);
    }
    std::vector<std::uint32_t> slots_;
    std::vector<Key> keys_;
};

std::int64_t float_key(float f) {
    if (f == 0.f) f = 0.f;  // -0 and +0 are the same point
    std::uint32_t bits;
    std::memcpy(&bits, &f, sizeof bits);
    return bits;
}

std::int64_t double_key(double d) {
    if (d == 0.0) d = 0.0;
    std::int64_t bits;
    std::memcpy(&bits, &d, sizeof bits);
    return bits;
}

Key key_of(const Eigen::Vector3d& p, double tol) {
    if (tol > 0)
        return {static_cast<std::int64_t>(std::floor(p.x() / tol)),
                static_cast<std::int64_t>(std::floor(p.y() / tol)),
                static_cast<std::int64_t>(std::floor(p.z() / tol))};
    return {double_key(p.x()), double_key(p.y()), double_key(p.z())};
}

/// Tolerance welding: a point joins the first earlier representative within `tol` found in its
/// grid cell or the 26 around it (so points either side of a cell border still merge).
class ToleranceWelder {
  public:
    explicit ToleranceWelder(double tol) : tol_(tol) {}
    std::uint32_t id_of(const Eigen::Vector3d& p, std::vector<Eigen::Vector3d>& reps) {
        const Key c = key_of(p, tol_);
        for (std::int64_t dx = -1; dx <= 1; ++dx)
            for (std::int64_t dy = -1; dy <= 1; ++dy)
                for (std::int64_t dz = -1; dz <= 1; ++dz) {
                    auto it = cells_.find({c[0] + dx, c[1] + dy, c[2] + dz});
                    if (it == cells_.end()) continue;
                    for (std::uint32_t id : it->second)
                        if ((reps[id] - p).squaredNorm() <= tol_ * tol_) return id;
                }
        const auto id = static_cast<std::uint32_t>(reps.size());
        reps.push_back(p);
        cells_[c].push_back(id);
        return id;
    }

  private:
    struct KeyHash {
        std::size_t operator()(const Key& k) const { return hash_key(k); }
    };
    double tol_;
    std::unordered_map<Key, std::vector<std::uint32_t>, KeyHash> cells_;
};

}  // namespace

MeshArrays weld_corners(const std::vector<std::array<float, 3>>& corners, double tolerance_mm) {
    MeshArrays soup;
    const std::size_t n = corners.size() / 3;
    soup.triangles.resize(n);
    // Closed meshes have about one vertex per two triangles; the table grows if that is wrong.
    soup.positions.reserve(n / 2 + 16);
    if (tolerance_mm > 0) {
        ToleranceWelder welder(tolerance_mm);
        for (std::size_t c = 0; c < 3 * n; ++c) {
            const auto& p = corners[c];
            soup.triangles[c / 3][c % 3] =
                welder.id_of(Eigen::Vector3d(p[0], p[1], p[2]), soup.positions);
        }
        return soup;
    }
    KeyTable table(n / 2 + 16);
    for (std::size_t c = 0; c < 3 * n; ++c) {
        const auto& p = corners[c];
        const Key k{float_key(p[0]), float_key(p[1]), float_key(p[2])};
        bool inserted = false;
        const std::uint32_t id = table.find_or_insert(k, inserted);
        if (inserted) soup.positions.emplace_back(p[0], p[1], p[2]);
        soup.triangles[c / 3][c % 3] = id;
    }
    return soup;
}

void weld_positions(MeshArrays& soup, double tolerance_mm) {
    std::vector<std::uint32_t> remap(soup.positions.size());
    std::vector<Eigen::Vector3d> kept;
    kept.reserve(soup.positions.size());
    if (tolerance_mm > 0) {
        ToleranceWelder welder(tolerance_mm);
        for (std::size_t i = 0; i < soup.positions.size(); ++i)
            remap[i] = welder.id_of(soup.positions[i], kept);
    } else {
        KeyTable table(soup.positions.size());
        for (std::size_t i = 0; i < soup.positions.size(); ++i) {
            bool inserted = false;
            remap[i] = table.find_or_insert(key_of(soup.positions[i], 0.0), inserted);
            if (inserted) kept.push_back(soup.positions[i]);
        }
    }
    for (auto& t : soup.triangles)
        for (auto& v : t)
            if (v < remap.size())
                v = remap[v];  // out-of-range indices stay for build_trimesh to report
    soup.positions.swap(kept);
}

}  // namespace crownprep::geo::io_detail

#include "geometry/volume/segmentation.h"

// [SECTION] voxel helpers: neighbourhoods, BFS, morphology
// [SECTION] segment_tooth
// [SECTION] largest_component_seed, automatic_tooth_seed

#include <Eigen/Geometry>
#include <Eigen/LU>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "geometry/mesh_ops/decimate.h"
#include "geometry/mesh_ops/smooth.h"
#include "geometry/volume/iso_surface.h"

namespace crownprep::geo {

namespace {

// ---------------------------------------------------------------------------------------------
// [SECTION] voxel helpers
// ---------------------------------------------------------------------------------------------

using Offsets = std::vector<std::array<int, 3>>;

/// Neighbour offsets: 6 (faces), 18 (+ edges) or 26 (+ corners).
Offsets neighbourhood(int connectivity) {
    Offsets o;
    for (int dk = -1; dk <= 1; ++dk)
        for (int dj = -1; dj <= 1; ++dj)
            for (int di = -1; di <= 1; ++di) {
                const int n = std::abs(di) + std::abs(dj) + std::abs(dk);
                if (n == 0) continue;
                if (connectivity == 6 && n > 1) continue;
                if (connectivity == 18 && n > 2) continue;
                o.push_back({di, dj, dk});
            }
    return o;
}

/// Ball of radius r voxels (offsets with |d|² ≤ r²), centre included.
Offsets ball(int r) {
    Offsets o;
    for (int dk = -r; dk <= r; ++dk)
        for (int dj = -r; dj <= r; ++dj)
            for (int di = -r; di <= r; ++di)
                if (di * di + dj * dj + dk * dk <= r * r) o.push_back({di, dj, dk});
    return o;
}

/// A box of voxels [lo, hi] (inclusive) of a bigger grid, with its own dense arrays.
struct Box {
    std::array<int, 3> lo{}, hi{};
    std::array<int, 3> dims() const {
        return {hi[0] - lo[0] + 1, hi[1] - lo[1] + 1, hi[2] - lo[2] + 1};
    }
    std::size_t size() const {
        const auto d = dims();
        return std::size_t(d[0]) * std::size_t(d[1]) * std::size_t(d[2]);
    }
    std::size_t index(int i, int j, int k) const {  // local coordinates
        const auto d = dims();
        return std::size_t(i) +
               std::size_t(d[0]) * (std::size_t(j) + std::size_t(d[1]) * std::size_t(k));
    }
};

/// Labels (value 1 → `label`) the component of `inside` voxels connected to `start` in a dense
/// grid of `dims`; returns the voxels reached. Voxels must hold 1 to be visited.
std::vector<std::size_t> flood(std::vector<std::uint8_t>& cells, const std::array<int, 3>& dims,
                               std::size_t start, std::uint8_t from, std::uint8_t to,
                               const Offsets& nb) {
    std::vector<std::size_t> out;
    if (cells[start] != from) return out;
    const std::size_t nx = std::size_t(dims[0]), nxy = nx * std::size_t(dims[1]);
    cells[start] = to;
    out.push_back(start);
    for (std::size_t head = 0; head < out.size(); ++head) {
        const std::size_t id = out[head];
        const int k = int(id / nxy), j = int((id % nxy) / nx), i = int(id % nx);
        for (const auto& d : nb) {
            const int a = i + d[0], b = j + d[1], c = k + d[2];
            if (a < 0 || b < 0 || c < 0 || a >= dims[0] || b >= dims[1] || c >= dims[2]) continue;
            const std::size_t n = std::size_t(a) + nx * std::size_t(b) + nxy * std::size_t(c);
            if (cells[n] != from) continue;
            cells[n] = to;
            out.push_back(n);
        }
    }
    return out;
}

/// Erosion (all) or dilation (any) of a 0/1 grid by `se`; outside the grid counts as 0.
std::vector<std::uint8_t> morph(const std::vector<std::uint8_t>& m, const std::array<int, 3>& d,
                                const Offsets& se, bool erode) {
    std::vector<std::uint8_t> out(m.size(), 0);
    const std::size_t nx = std::size_t(d[0]), nxy = nx * std::size_t(d[1]);
    for (int k = 0; k < d[2]; ++k)
        for (int j = 0; j < d[1]; ++j)
            for (int i = 0; i < d[0]; ++i) {
                const std::size_t id = std::size_t(i) + nx * std::size_t(j) + nxy * std::size_t(k);
                if (erode && !m[id]) continue;
                if (!erode && m[id]) {
                    out[id] = 1;
                    continue;
                }
                bool result = erode;
                for (const auto& o : se) {
                    const int a = i + o[0], b = j + o[1], c = k + o[2];
                    const bool in = a >= 0 && b >= 0 && c >= 0 && a < d[0] && b < d[1] &&
                                    c < d[2] &&
                                    m[std::size_t(a) + nx * std::size_t(b) + nxy * std::size_t(c)];
                    if (erode && !in) {
                        result = false;
                        break;
                    }
                    if (!erode && in) {
                        result = true;
                        break;
                    }
                }
                out[id] = result;
            }
    return out;
}

std::string fmt_point(const Eigen::Vector3d& p) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "(%.2f, %.2f, %.2f)", p.x(), p.y(), p.z());
    return buf;
}
std::string fmt_mm(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.2f", v);
    return buf;
}

/// The nearest voxel >= thr to `p` (continuous voxel coords) within `radius_mm`, or -1.
std::ptrdiff_t nearest_above(const Volume& vol, const Eigen::Vector3d& p_mm, int thr,
                             double radius_mm, double* distance_mm) {
    const Eigen::Vector3d c = vol.patient_to_voxel(p_mm);
    std::array<int, 3> lo{}, hi{};
    for (int a = 0; a < 3; ++a) {
        const double r = radius_mm / vol.spacing_mm[a] + 1;
        lo[std::size_t(a)] = std::max(0, int(std::floor(c[a] - r)));
        hi[std::size_t(a)] = std::min(vol.dims[std::size_t(a)] - 1, int(std::ceil(c[a] + r)));
    }
    std::ptrdiff_t best = -1;
    double best_d = radius_mm;
    for (int k = lo[2]; k <= hi[2]; ++k)
        for (int j = lo[1]; j <= hi[1]; ++j)
            for (int i = lo[0]; i <= hi[0]; ++i) {
                if (vol.at(i, j, k) < thr) continue;
                const double d = (vol.voxel_to_patient(Eigen::Vector3d(i, j, k)) - p_mm).norm();
                if (d <= best_d) {
                    best_d = d;
                    best = std::ptrdiff_t(vol.index(i, j, k));
                }
            }
    if (distance_mm) *distance_mm = best_d;
    return best;
}

/// The marked voxel (cells != 0) of a dense grid nearest to voxel `from`, within `radius_mm`
/// (spacing-scaled distance), or -1; the distance goes to `distance_mm`.
std::ptrdiff_t nearest_marked(const std::vector<std::uint8_t>& cells,
                              const std::array<int, 3>& dims, const Eigen::Vector3d& spacing,
                              const std::array<int, 3>& from, double radius_mm,
                              double* distance_mm) {
    std::array<int, 3> lo{}, hi{};
    for (std::size_t a = 0; a < 3; ++a) {
        const double r = std::min(radius_mm / spacing[int(a)] + 1, double(dims[a]));
        lo[a] = std::max(0, int(std::floor(from[a] - r)));
        hi[a] = std::min(dims[a] - 1, int(std::ceil(from[a] + r)));
    }
    const std::size_t nx = std::size_t(dims[0]), nxy = nx * std::size_t(dims[1]);
    std::ptrdiff_t best = -1;
    double best_d2 = radius_mm * radius_mm;
    for (int k = lo[2]; k <= hi[2]; ++k)
        for (int j = lo[1]; j <= hi[1]; ++j)
            for (int i = lo[0]; i <= hi[0]; ++i) {
                const std::size_t id = std::size_t(i) + nx * std::size_t(j) + nxy * std::size_t(k);
                if (!cells[id]) continue;
                const double d2 =
                    spacing.cwiseProduct(Eigen::Vector3d(i - from[0], j - from[1], k - from[2]))
                        .squaredNorm();
                if (d2 <= best_d2) {
                    best_d2 = d2;
                    best = std::ptrdiff_t(id);
                }
            }
    if (distance_mm) *distance_mm = std::sqrt(best_d2);
    return best;
}

int threshold_of(double iso) {
    return int(std::clamp(std::ceil(iso), -32767.0, 32767.0));
}

/// Signed volume (mm³) and face count of each edge-connected face component of `mesh`.
struct FaceComponents {
    std::vector<int> label;  // per face
    std::vector<std::size_t> faces;
    std::vector<double> volume;
    std::vector<BoundingBox> box;
};

FaceComponents face_components(const TriMesh& mesh) {
    FaceComponents fc;
    fc.label.assign(mesh.n_faces(), -1);
    std::vector<TriMesh::FaceHandle> stack;
    for (auto f0 : mesh.faces()) {
        if (fc.label[std::size_t(f0.idx())] >= 0) continue;
        const int id = int(fc.faces.size());
        fc.faces.push_back(0);
        fc.volume.push_back(0.0);
        fc.box.emplace_back();
        stack.assign(1, f0);
        fc.label[std::size_t(f0.idx())] = id;
        while (!stack.empty()) {
            const auto f = stack.back();
            stack.pop_back();
            ++fc.faces.back();
            std::array<Eigen::Vector3d, 3> p;
            int c = 0;
            for (auto v : mesh.fv_range(f)) {
                p[std::size_t(c++)] = to_eigen(mesh.point(v));
                fc.box.back().extend(p[std::size_t(c - 1)]);
            }
            fc.volume.back() += p[0].dot(p[1].cross(p[2])) / 6.0;
            for (auto g : mesh.ff_range(f))
                if (fc.label[std::size_t(g.idx())] < 0) {
                    fc.label[std::size_t(g.idx())] = id;
                    stack.push_back(g);
                }
        }
    }
    return fc;
}

bool box_inside(const BoundingBox& inner, const BoundingBox& outer) {
    return (inner.min.array() >= outer.min.array()).all() &&
           (inner.max.array() <= outer.max.array()).all();
}

Error cancelled_error() {
    return Error{ErrorCode::Cancelled, "segmentation cancelled"};
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// [SECTION] segment_tooth
// ---------------------------------------------------------------------------------------------

Result<TriMesh> segment_tooth(const Volume& vol, const Eigen::Vector3d& seed,
                              const SegmentationOptions& opt, const Progress& progress,
                              Report* report) {
    if (auto ok = validate_volume(vol); !ok) return ok.error();
    if (opt.connectivity != 6 && opt.connectivity != 26)
        return Error{ErrorCode::InvalidInput, "segmentation connectivity must be 6 or 26, not " +
                                                  std::to_string(opt.connectivity)};
    if (opt.opening_radius_vox < 0 || opt.opening_radius_vox > 8)
        return Error{ErrorCode::InvalidInput, "opening radius " +
                                                  std::to_string(opt.opening_radius_vox) +
                                                  " voxels is out of range [0, 8]"};
    if (opt.regrow_vox < 0 || opt.regrow_vox > 8)
        return Error{ErrorCode::InvalidInput, "rim regrowth of " + std::to_string(opt.regrow_vox) +
                                                  " voxels is out of range [0, 8]"};
    if (!std::isfinite(opt.iso_hu) || !std::isfinite(opt.separation_hu) || !seed.allFinite())
        return Error{ErrorCode::InvalidInput,
                     "segmentation: iso value, separation threshold and seed must be finite"};
    Report local;
    Report& rep = report ? *report : local;
    const int thr = threshold_of(opt.iso_hu);
    const std::string iso_text = std::to_string(int(std::lround(opt.iso_hu)));

    // Seed voxel.
    const Eigen::Vector3d sv = vol.patient_to_voxel(seed);
    const std::array<int, 3> si{int(std::lround(sv.x())), int(std::lround(sv.y())),
                                int(std::lround(sv.z()))};
    if (!vol.contains(si[0], si[1], si[2]))
        return Error{ErrorCode::InvalidInput,
                     "seed " + fmt_point(seed) + " mm lies outside the volume (voxel " +
                         std::to_string(si[0]) + ", " + std::to_string(si[1]) + ", " +
                         std::to_string(si[2]) + " of " + std::to_string(vol.dims[0]) + "x" +
                         std::to_string(vol.dims[1]) + "x" + std::to_string(vol.dims[2]) + ")"};
    std::size_t seed_id = vol.index(si[0], si[1], si[2]);
    if (vol.hu[seed_id] < thr) {
        double d = 0;
        const std::ptrdiff_t near = nearest_above(vol, seed, thr, opt.seed_search_mm, &d);
        if (near < 0) {
            constexpr double kFar = 20.0;
            const std::ptrdiff_t far = nearest_above(vol, seed, thr, kFar, &d);
            return Error{ErrorCode::InvalidInput,
                         "seed " + fmt_point(seed) + " is not on a tooth: nearest voxel above " +
                             iso_text + " HU is " +
                             (far < 0 ? "more than " + fmt_mm(kFar) : fmt_mm(d)) +
                             " mm away (search radius " + fmt_mm(opt.seed_search_mm) +
                             " mm); pick a point inside the tooth or lower --iso"};
        }
        seed_id = std::size_t(near);
        rep.warn("seed " + fmt_point(seed) + " is below " + iso_text + " HU; moved " + fmt_mm(d) +
                 " mm to the nearest voxel above");
    }
    progress.report(0.05, "segment: component");

    // Component of the threshold mask at the seed, over the whole volume (one byte per voxel).
    const Offsets nb = neighbourhood(opt.connectivity);
    std::vector<std::uint8_t> cells(vol.num_voxels());
    for (std::size_t n = 0; n < cells.size(); ++n) cells[n] = vol.hu[n] >= thr;
    const std::vector<std::size_t> comp = flood(cells, vol.dims, seed_id, 1, 2, nb);
    if (progress.cancelled()) return cancelled_error();
    const int margin = opt.opening_radius_vox + 3;
    Box crop;
    crop.lo = {vol.dims[0], vol.dims[1], vol.dims[2]};
    crop.hi = {-1, -1, -1};
    {
        const std::size_t nx = std::size_t(vol.dims[0]), nxy = nx * std::size_t(vol.dims[1]);
        for (std::size_t id : comp) {
            const int p[3] = {int(id % nx), int((id % nxy) / nx), int(id / nxy)};
            for (std::size_t a = 0; a < 3; ++a) {
                crop.lo[a] = std::min(crop.lo[a], p[a]);
                crop.hi[a] = std::max(crop.hi[a], p[a]);
            }
        }
        for (std::size_t a = 0; a < 3; ++a) {
            crop.lo[a] = std::max(0, crop.lo[a] - margin);
            crop.hi[a] = std::min(vol.dims[a] - 1, crop.hi[a] + margin);
        }
    }
    const auto cd = crop.dims();
    std::vector<std::uint8_t> mask(crop.size(), 0);
    for (int k = 0; k < cd[2]; ++k)
        for (int j = 0; j < cd[1]; ++j)
            for (int i = 0; i < cd[0]; ++i)
                mask[crop.index(i, j, k)] =
                    cells[vol.index(i + crop.lo[0], j + crop.lo[1], k + crop.lo[2])] == 2;
    cells.clear();
    cells.shrink_to_fit();
    const std::array<int, 3> sl{
        int(seed_id % std::size_t(vol.dims[0])) - crop.lo[0],
        int((seed_id / std::size_t(vol.dims[0])) % std::size_t(vol.dims[1])) - crop.lo[1],
        int(seed_id / (std::size_t(vol.dims[0]) * std::size_t(vol.dims[1]))) - crop.lo[2]};
    progress.report(0.2, "segment: core");

    // Bone touches the tooth above iso_hu where the ligament is thinner than a voxel, but stays
    // below the separation threshold (between cortical bone and dentin). The core: voxels of the
    // component at or above it, connected to the seed: the tooth without its partial-volume rim.
    const int sep = std::max(thr, threshold_of(opt.separation_hu));
    const std::size_t component_voxels =
        std::size_t(std::count(mask.begin(), mask.end(), std::uint8_t{1}));
    std::vector<std::uint8_t> core(crop.size(), 0);
    for (int k = 0; k < cd[2]; ++k)
        for (int j = 0; j < cd[1]; ++j)
            for (int i = 0; i < cd[0]; ++i) {
                const std::size_t c = crop.index(i, j, k);
                core[c] = mask[c] && vol.at(i + crop.lo[0], j + crop.lo[1], k + crop.lo[2]) >= sep;
            }
    std::size_t start = crop.index(sl[0], sl[1], sl[2]);
    if (sep > thr && !core[start]) {
        // The seed (or the voxel it moved to) is in the rim or in the pulp.
        double d = 0;
        const std::ptrdiff_t near =
            nearest_marked(core, cd, vol.spacing_mm, sl, opt.seed_search_mm, &d);
        if (near >= 0) {
            start = std::size_t(near);
        } else {
            rep.warn("no voxel reaches the separation threshold (" +
                     std::to_string(int(std::lround(opt.separation_hu))) + " HU) within " +
                     fmt_mm(opt.seed_search_mm) +
                     " mm of the seed; segmenting at the iso value alone, so bone touching the "
                     "tooth is cut off by the opening only");
            core = mask;
        }
    }
    // Bright voxels not connected to the seed's core (other teeth, noise in the bone): the rim
    // never grows into them.
    std::vector<std::uint8_t> foreign(crop.size(), 0);
    flood(core, cd, start, 1, 2, nb);
    for (std::size_t n = 0; n < core.size(); ++n) {
        foreign[n] = core[n] == 1;
        core[n] = core[n] == 2;
    }
    if (progress.cancelled()) return cancelled_error();

    // The rim grows back: up to regrow_vox face-neighbour steps from the core into voxels of the
    // component, never uphill. One face step from the core is rim, not bone: the ligament keeps
    // bone farther than a voxel from anything bright enough for the core. Further steps can reach
    // bone, but only uphill from the darker rim voxel between (mostly: noise and blur make that
    // rule leaky, hence one step by default).
    {
        const Offsets nb6 = neighbourhood(6);
        const std::size_t nx = std::size_t(cd[0]), nxy = nx * std::size_t(cd[1]);
        const auto hu_at = [&](std::size_t id) {
            return vol.at(int(id % nx) + crop.lo[0], int((id % nxy) / nx) + crop.lo[1],
                          int(id / nxy) + crop.lo[2]);
        };
        std::vector<std::size_t> frontier, next;
        for (std::size_t n = 0; n < core.size(); ++n)
            if (core[n]) frontier.push_back(n);
        for (int step = 0; step < opt.regrow_vox && !frontier.empty(); ++step) {
            next.clear();
            for (std::size_t id : frontier) {
                const int k = int(id / nxy), j = int((id % nxy) / nx), i = int(id % nx);
                const std::int16_t from = hu_at(id);
                for (const auto& o : nb6) {
                    const int a = i + o[0], b = j + o[1], c = k + o[2];
                    if (a < 0 || b < 0 || c < 0 || a >= cd[0] || b >= cd[1] || c >= cd[2]) continue;
                    const std::size_t n =
                        std::size_t(a) + nx * std::size_t(b) + nxy * std::size_t(c);
                    if (core[n] || !mask[n] || foreign[n] || hu_at(n) > from) continue;
                    core[n] = 1;
                    next.push_back(n);
                }
            }
            frontier.swap(next);
        }
    }
    mask.swap(core);
    const std::size_t separated =
        std::size_t(std::count(mask.begin(), mask.end(), std::uint8_t{1}));
    if (separated < component_voxels * 9 / 10)
        rep.warn("the separation threshold cut off " +
                 std::to_string(component_voxels - separated) + " of the " +
                 std::to_string(component_voxels) + " voxels above " + iso_text +
                 " HU connected to the seed (bone or other bright structures touching the tooth)");
    if (progress.cancelled()) return cancelled_error();
    progress.report(0.3, "segment: opening");

    // Opening against thin bridges left (neighbouring teeth in contact, bone brighter than the
    // separation threshold), then the opened component nearest the seed.
    if (opt.opening_radius_vox > 0) {
        const Offsets se = ball(opt.opening_radius_vox);
        std::vector<std::uint8_t> opened = morph(morph(mask, cd, se, true), cd, se, false);
        if (progress.cancelled()) return cancelled_error();
        if (!opened[start]) {
            double d = 0;
            const std::ptrdiff_t near = nearest_marked(opened, cd, vol.spacing_mm, sl,
                                                       std::numeric_limits<double>::infinity(), &d);
            if (near < 0)
                return Error{
                    ErrorCode::InvalidInput,
                    "nothing of the structure at the seed survives an opening of radius " +
                        std::to_string(opt.opening_radius_vox) +
                        " voxels: it is only a voxel or two thick (noise or a thin shell, not a "
                        "tooth); place the seed inside a tooth or lower the iso-value"};
            start = std::size_t(near);
            rep.warn(
                "the seed voxel was removed by the opening; using the nearest remaining voxel, " +
                fmt_mm(d) + " mm away");
        }
        flood(opened, cd, start, 1, 2, nb);
        for (std::size_t n = 0; n < mask.size(); ++n) mask[n] = opened[n] == 2;
        const std::size_t after =
            std::size_t(std::count(mask.begin(), mask.end(), std::uint8_t{1}));
        if (after < separated * 9 / 10)
            rep.warn("the opening removed " + std::to_string(separated - after) + " of " +
                     std::to_string(separated) +
                     " voxels of the tooth (bridges to bone or neighbouring teeth, thin parts)");
    }
    if (progress.cancelled()) return cancelled_error();

    // Enclosed background (pulp): not reachable from the crop border through background voxels.
    // 18-connected, the background connectivity of the iso-surface's case table.
    std::vector<std::uint8_t> filled(mask.size(), 0);
    {
        std::vector<std::uint8_t> bg(mask.size());
        for (std::size_t n = 0; n < mask.size(); ++n) bg[n] = !mask[n];
        const Offsets nb18 = neighbourhood(18);
        for (int k = 0; k < cd[2]; ++k)
            for (int j = 0; j < cd[1]; ++j)
                for (int i = 0; i < cd[0]; ++i) {
                    const bool border = i == 0 || j == 0 || k == 0 || i == cd[0] - 1 ||
                                        j == cd[1] - 1 || k == cd[2] - 1;
                    if (border && bg[crop.index(i, j, k)] == 1)
                        flood(bg, cd, crop.index(i, j, k), 1, 2, nb18);
                }
        std::size_t cavities = 0;
        for (std::size_t n = 0; n < mask.size(); ++n)
            if (bg[n] == 1) {
                ++cavities;
                if (opt.fill_pulp) {
                    filled[n] = 1;
                    mask[n] = 1;
                }
            }
        if (cavities && opt.fill_pulp)
            rep.warn("filled " + std::to_string(cavities) + " enclosed voxels (pulp cavity)");
    }

    // Tight box of the mask + 2 voxels, and the grey values restricted to it.
    Box sub;
    sub.lo = {cd[0], cd[1], cd[2]};
    sub.hi = {-1, -1, -1};
    for (int k = 0; k < cd[2]; ++k)
        for (int j = 0; j < cd[1]; ++j)
            for (int i = 0; i < cd[0]; ++i)
                if (mask[crop.index(i, j, k)]) {
                    const int p[3] = {i, j, k};
                    for (std::size_t a = 0; a < 3; ++a) {
                        sub.lo[a] = std::min(sub.lo[a], p[a]);
                        sub.hi[a] = std::max(sub.hi[a], p[a]);
                    }
                }
    for (std::size_t a = 0; a < 3; ++a) {
        sub.lo[a] = std::max(0, sub.lo[a] - 2);
        sub.hi[a] = std::min(cd[a] - 1, sub.hi[a] + 2);
    }
    const auto sd = sub.dims();
    // Shell: the 26-neighbourhood dilation of the mask (separable 3x3x3 max).
    std::vector<std::uint8_t> shell(sub.size(), 0);
    for (int k = 0; k < sd[2]; ++k)
        for (int j = 0; j < sd[1]; ++j)
            for (int i = 0; i < sd[0]; ++i)
                shell[sub.index(i, j, k)] =
                    mask[crop.index(i + sub.lo[0], j + sub.lo[1], k + sub.lo[2])];
    for (int axis = 0; axis < 3; ++axis) {
        std::vector<std::uint8_t> next(shell.size(), 0);
        for (int k = 0; k < sd[2]; ++k)
            for (int j = 0; j < sd[1]; ++j)
                for (int i = 0; i < sd[0]; ++i) {
                    std::uint8_t m = 0;
                    for (int d = -1; d <= 1 && !m; ++d) {
                        int p[3] = {i, j, k};
                        p[axis] += d;
                        if (p[axis] < 0 || p[axis] >= sd[std::size_t(axis)]) continue;
                        m = shell[sub.index(p[0], p[1], p[2])];
                    }
                    next[sub.index(i, j, k)] = m;
                }
        shell.swap(next);
    }
    VoxelGrid g = vol.grid();
    g.dims = sd;
    g.origin_mm = vol.voxel_to_patient(
        Eigen::Vector3d(sub.lo[0] + crop.lo[0], sub.lo[1] + crop.lo[1], sub.lo[2] + crop.lo[2]));
    auto work = make_volume(g, -1000);
    if (!work) return work.error();
    const std::int16_t below = std::int16_t(thr - 1);
    const std::int16_t air = std::int16_t(std::min(-1000, thr - 1));
    for (int k = 0; k < sd[2]; ++k)
        for (int j = 0; j < sd[1]; ++j)
            for (int i = 0; i < sd[0]; ++i) {
                const std::size_t ci = crop.index(i + sub.lo[0], j + sub.lo[1], k + sub.lo[2]);
                const std::int16_t v =
                    vol.at(i + sub.lo[0] + crop.lo[0], j + sub.lo[1] + crop.lo[1],
                           k + sub.lo[2] + crop.lo[2]);
                std::int16_t& w = work->at(i, j, k);
                if (mask[ci])
                    w = filled[ci] ? std::max<std::int16_t>(v, std::int16_t(thr)) : v;
                else if (shell[sub.index(i, j, k)])
                    w = std::min(v, below);
                else
                    w = air;
            }
    if (progress.cancelled()) return cancelled_error();
    progress.report(0.4, "segment: iso-surface");

    IsoSurfaceOptions iso_opt;
    iso_opt.close_at_border = true;
    iso_opt.threads = opt.threads;
    auto soup = extract_iso_surface(*work, opt.iso_hu, iso_opt,
                                    progress.cancel ? Progress{{}, progress.cancel} : Progress{});
    if (!soup) return soup.error();
    if (soup->triangles.empty())
        return Error{ErrorCode::SolverFailed,
                     "segmentation produced no surface at " + iso_text + " HU"};
    Report build_report;
    auto built = build_trimesh(*soup, &build_report);
    if (!built) return built.error();
    rep.merge(build_report);
    TriMesh mesh = std::move(*built);
    progress.report(0.7, "segment: components");

    // Keep the largest component (and, with the pulp kept, the cavities inside it).
    const FaceComponents fc = face_components(mesh);
    const std::size_t largest =
        std::size_t(std::max_element(fc.faces.begin(), fc.faces.end()) - fc.faces.begin());
    std::vector<char> keep(fc.faces.size(), 0);
    keep[largest] = 1;
    std::size_t kept_cavities = 0, dropped = 0;
    for (std::size_t c = 0; c < fc.faces.size(); ++c) {
        if (c == largest) continue;
        if (!opt.fill_pulp && fc.volume[c] < 0 && box_inside(fc.box[c], fc.box[largest])) {
            keep[c] = 1;
            ++kept_cavities;
        } else {
            ++dropped;
        }
    }
    if (dropped) {
        for (auto f : mesh.faces())
            if (!keep[std::size_t(fc.label[std::size_t(f.idx())])]) mesh.delete_face(f, true);
        mesh.garbage_collection();
        rep.warn("dropped " + std::to_string(dropped) + " small surface pieces besides the tooth");
    }
    if (kept_cavities)
        rep.warn("kept " + std::to_string(kept_cavities) + " inner cavity surface(s) (pulp)");
    if (fc.volume[largest] <= 0)
        return Error{ErrorCode::SolverFailed,
                     "the tooth surface came out inside-out (negative volume)"};
    mesh.update_normals();
    if (progress.cancelled()) return cancelled_error();

    if (opt.smooth_iterations > 0) {
        progress.report(0.8, "segment: smooth");
        taubin_smooth(mesh, opt.smooth_iterations);
    }
    if (opt.target_faces > 0 && opt.target_faces < mesh.n_faces()) {
        progress.report(0.9, "segment: decimate");
        auto d = decimate(mesh, DecimateOptions{.target_faces = opt.target_faces}, progress);
        if (!d) return d.error();
        if (!d->reached_target)
            rep.warn("decimation stopped at " + std::to_string(d->faces_after) + " faces (target " +
                     std::to_string(opt.target_faces) + ")");
    }
    progress.report(1.0, "segment: done");
    return mesh;
}

// ---------------------------------------------------------------------------------------------
// [SECTION] largest_component_seed
// ---------------------------------------------------------------------------------------------

namespace {

/// The largest connected component of voxels >= `threshold` (voxel indices; empty when none).
Result<std::vector<std::size_t>> largest_component(const Volume& vol, int threshold,
                                                   int connectivity, const Progress& progress) {
    std::vector<std::uint8_t> cells(vol.num_voxels());
    for (std::size_t n = 0; n < cells.size(); ++n) cells[n] = vol.hu[n] >= threshold;
    const Offsets nb = neighbourhood(connectivity);
    std::vector<std::size_t> best;
    for (std::size_t n = 0; n < cells.size(); ++n) {
        if (cells[n] != 1) continue;
        if (progress.cancelled()) return Error{ErrorCode::Cancelled, "seed search cancelled"};
        std::vector<std::size_t> comp = flood(cells, vol.dims, n, 1, 2, nb);
        if (comp.size() > best.size()) best.swap(comp);
    }
    return best;
}

/// The voxel of `component` nearest to its centroid (mm), in patient mm.
Eigen::Vector3d central_voxel(const Volume& vol, const std::vector<std::size_t>& component) {
    const std::size_t nx = std::size_t(vol.dims[0]), nxy = nx * std::size_t(vol.dims[1]);
    auto ijk = [&](std::size_t id) {
        return Eigen::Vector3d(double(id % nx), double((id % nxy) / nx), double(id / nxy));
    };
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (std::size_t id : component) c += ijk(id);
    c /= double(component.size());
    std::size_t pick = component.front();
    double dmin = std::numeric_limits<double>::infinity();
    for (std::size_t id : component) {
        const double d = vol.spacing_mm.cwiseProduct(ijk(id) - c).squaredNorm();
        if (d < dmin) {
            dmin = d;
            pick = id;
        }
    }
    return vol.voxel_to_patient(ijk(pick));
}

Result<void> check_seed_inputs(const Volume& vol, double iso_hu, int connectivity) {
    if (auto ok = validate_volume(vol); !ok) return ok.error();
    if (connectivity != 6 && connectivity != 26)
        return Error{ErrorCode::InvalidInput,
                     "connectivity must be 6 or 26, not " + std::to_string(connectivity)};
    if (!std::isfinite(iso_hu)) return Error{ErrorCode::InvalidInput, "iso value is not finite"};
    return {};
}

}  // namespace

Result<Eigen::Vector3d> largest_component_seed(const Volume& vol, double iso_hu, int connectivity,
                                               const Progress& progress) {
    if (auto ok = check_seed_inputs(vol, iso_hu, connectivity); !ok) return ok.error();
    auto best = largest_component(vol, threshold_of(iso_hu), connectivity, progress);
    if (!best) return best.error();
    if (best->empty())
        return Error{ErrorCode::NotFound, "no voxel reaches " +
                                              std::to_string(int(std::lround(iso_hu))) +
                                              " HU in the volume; lower --iso"};
    return central_voxel(vol, *best);
}

Result<AutoSeed> automatic_tooth_seed(const Volume& vol, double iso_hu,
                                      const AutoSeedOptions& options, const Progress& progress) {
    if (auto ok = check_seed_inputs(vol, iso_hu, options.connectivity); !ok) return ok.error();
    if (!std::isfinite(options.enamel_hu) || !(options.min_enamel_mm3 >= 0.0))
        return Error{ErrorCode::InvalidInput,
                     "automatic seed: enamel_hu must be finite and min_enamel_mm3 >= 0"};
    const double voxel_mm3 = vol.spacing_mm.prod();
    // The seed must also be above the iso value, so the enamel threshold is never below it.
    const double enamel_hu = std::max(options.enamel_hu, iso_hu);
    auto enamel = largest_component(vol, threshold_of(enamel_hu), options.connectivity, progress);
    if (!enamel) return enamel.error();
    AutoSeed seed;
    if (!enamel->empty() && double(enamel->size()) * voxel_mm3 >= options.min_enamel_mm3) {
        seed.position_mm = central_voxel(vol, *enamel);
        seed.from_enamel = true;
        seed.threshold_hu = enamel_hu;
        seed.component_mm3 = double(enamel->size()) * voxel_mm3;
        return seed;
    }
    auto any = largest_component(vol, threshold_of(iso_hu), options.connectivity, progress);
    if (!any) return any.error();
    if (any->empty())
        return Error{ErrorCode::NotFound, "no voxel reaches " +
                                              std::to_string(int(std::lround(iso_hu))) +
                                              " HU in the volume; lower --iso"};
    seed.position_mm = central_voxel(vol, *any);
    seed.threshold_hu = iso_hu;
    seed.component_mm3 = double(any->size()) * voxel_mm3;
    return seed;
}

}  // namespace crownprep::geo

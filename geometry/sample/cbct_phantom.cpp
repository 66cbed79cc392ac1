#include "geometry/sample/cbct_phantom.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "geometry/volume/voxelize.h"

namespace crownprep::geo {

namespace {

/// Height (scan z, mm) of a closed polyline as a function of the angle about a vertical axis,
/// tabulated in 1° bins by rasterising each segment's angular span.
class AngularHeight {
public:
    AngularHeight(const std::vector<Eigen::Vector3d>& loop, const Eigen::Vector2d& centre, double fallback)
        : centre_(centre), table_(kBins, std::numeric_limits<double>::quiet_NaN()) {
        const std::size_t n = loop.size();
        for (std::size_t s = 0; s < n && n >= 2; ++s) {
            const Eigen::Vector3d& a = loop[s];
            const Eigen::Vector3d& b = loop[(s + 1) % n];
            double ta = angle(a.head<2>()), tb = angle(b.head<2>());
            double dt = tb - ta;
            if (dt > M_PI) dt -= 2 * M_PI;
            if (dt < -M_PI) dt += 2 * M_PI;
            const int steps = std::max(1, int(std::ceil(std::abs(dt) / (2 * M_PI) * kBins)) * 2);
            for (int q = 0; q <= steps; ++q) {
                const double u = double(q) / steps;
                const int bin = bin_of(ta + u * dt);
                const double z = a.z() + u * (b.z() - a.z());
                double& cell = table_[std::size_t(bin)];
                cell = std::isnan(cell) ? z : std::min(cell, z);  // lowest crossing: conservative
            }
        }
        // Fill empty bins from the nearest filled one (or the fallback when the loop is empty).
        bool any = false;
        for (double v : table_) any = any || !std::isnan(v);
        if (!any) {
            std::fill(table_.begin(), table_.end(), fallback);
            return;
        }
        std::vector<double> filled = table_;
        for (int b = 0; b < kBins; ++b) {
            if (!std::isnan(table_[std::size_t(b)])) continue;
            for (int r = 1; r < kBins; ++r) {
                const double l = table_[std::size_t((b - r + kBins) % kBins)];
                const double h = table_[std::size_t((b + r) % kBins)];
                if (!std::isnan(l) || !std::isnan(h)) {
                    filled[std::size_t(b)] = std::isnan(l) ? h : std::isnan(h) ? l : 0.5 * (l + h);
                    break;
                }
            }
        }
        table_ = std::move(filled);
    }
    double at(const Eigen::Vector2d& xy) const {
        // Linear interpolation between bin centres.
        const double t = angle(xy) / (2 * M_PI) * kBins - 0.5;
        const double f = std::floor(t);
        const int b0 = ((int(f) % kBins) + kBins) % kBins, b1 = (b0 + 1) % kBins;
        const double w = t - f;
        return (1 - w) * table_[std::size_t(b0)] + w * table_[std::size_t(b1)];
    }

private:
    static constexpr int kBins = 720;
    double angle(const Eigen::Vector2d& xy) const {
        double a = std::atan2(xy.y() - centre_.y(), xy.x() - centre_.x());
        return a < 0 ? a + 2 * M_PI : a;
    }
    static int bin_of(double a) {
        int b = int(std::floor(a / (2 * M_PI) * kBins));
        return ((b % kBins) + kBins) % kBins;
    }
    Eigen::Vector2d centre_;
    std::vector<double> table_;
};

double smoothstep01(double x) {
    x = std::clamp(x, 0.0, 1.0);
    return x * x * (3 - 2 * x);
}

/// splitmix64 stream + Box–Muller: the same numbers on every platform (std distributions differ).
class NoiseRng {
public:
    explicit NoiseRng(std::uint64_t seed) : state_(seed * 0x9E3779B97F4A7C15ull + 0x632BE59BD9B4E019ull) {}
    double uniform() {  // (0, 1)
        return (double(next() >> 11) + 0.5) * (1.0 / 9007199254740992.0);
    }
    double gaussian() {
        if (has_spare_) {
            has_spare_ = false;
            return spare_;
        }
        const double r = std::sqrt(-2.0 * std::log(uniform()));
        const double t = 2.0 * M_PI * uniform();
        spare_ = r * std::sin(t);
        has_spare_ = true;
        return r * std::cos(t);
    }

private:
    std::uint64_t next() {
        std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        return z ^ (z >> 31);
    }
    std::uint64_t state_;
    double spare_ = 0;
    bool has_spare_ = false;
};

/// Separable Gaussian blur in place (sigma in voxels), edges replicated.
void gaussian_blur(std::vector<float>& data, const std::array<int, 3>& dims, double sigma) {
    if (!(sigma > 0.05)) return;
    const int radius = int(std::ceil(3.0 * sigma));
    std::vector<float> kernel(std::size_t(2 * radius + 1));
    double sum = 0;
    for (int t = -radius; t <= radius; ++t) sum += kernel[std::size_t(t + radius)] = float(std::exp(-0.5 * t * t / (sigma * sigma)));
    for (auto& w : kernel) w = float(w / sum);
    const std::size_t stride[3] = {1, std::size_t(dims[0]), std::size_t(dims[0]) * std::size_t(dims[1])};
    std::vector<float> line, out;
    for (int axis = 0; axis < 3; ++axis) {
        const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3, len = dims[axis];
        line.resize(std::size_t(len + 2 * radius));
        out.resize(std::size_t(len));
        for (int u2 = 0; u2 < dims[a2]; ++u2)
            for (int u1 = 0; u1 < dims[a1]; ++u1) {
                const std::size_t base = std::size_t(u1) * stride[a1] + std::size_t(u2) * stride[a2];
                for (int q = -radius; q < len + radius; ++q) {
                    const int c = std::clamp(q, 0, len - 1);
                    line[std::size_t(q + radius)] = data[base + std::size_t(c) * stride[axis]];
                }
                for (int q = 0; q < len; ++q) {
                    float acc = 0;
                    const float* src = line.data() + q;
                    for (int t = 0; t <= 2 * radius; ++t) acc += kernel[std::size_t(t)] * src[t];
                    out[std::size_t(q)] = acc;
                }
                for (int q = 0; q < len; ++q) data[base + std::size_t(q) * stride[axis]] = out[std::size_t(q)];
            }
    }
}

bool is_closed(const TriMesh& m) {
    for (auto e : m.edges())
        if (m.is_boundary(e)) return false;
    return true;
}

}  // namespace

Result<Volume> synthesize_cbct(const MolarAnatomy& anatomy, const Eigen::Isometry3d& scan_to_ct,
                               const CbctPhantomOptions& o, const Progress& progress) {
    if (anatomy.tooth.n_faces() == 0) return Error{ErrorCode::InvalidInput, "CBCT phantom: the tooth mesh is empty"};
    if (!is_closed(anatomy.tooth))
        return Error{ErrorCode::InvalidInput, "CBCT phantom: the tooth mesh has boundary edges (must be closed)"};
    if (!std::isfinite(o.voxel_mm) || !(o.voxel_mm > 0) || !std::isfinite(o.margin_mm) || o.margin_mm < 0)
        return Error{ErrorCode::InvalidInput, "CBCT phantom: voxel_mm must be > 0 and margin_mm >= 0"};
    if (!std::isfinite(o.blur_sigma_mm) || o.blur_sigma_mm < 0 || !std::isfinite(o.noise_hu) || o.noise_hu < 0)
        return Error{ErrorCode::InvalidInput, "CBCT phantom: blur and noise must be finite and >= 0"};
    const Eigen::Matrix3d R = scan_to_ct.linear();
    if (!scan_to_ct.matrix().allFinite() || (R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-6 ||
        R.determinant() < 0)
        return Error{ErrorCode::InvalidInput, "CBCT phantom: scan_to_ct must be a finite rigid motion (rotation + translation)"};
    const Eigen::Isometry3d ct_to_scan = scan_to_ct.inverse();

    // Grid: the tooth's CT-frame bounding box plus margin, direction identity.
    BoundingBox box;
    for (auto v : anatomy.tooth.vertices()) box.extend(scan_to_ct * to_eigen(anatomy.tooth.point(v)));
    const double h = o.voxel_mm;
    VoxelGrid grid;
    grid.spacing_mm = Eigen::Vector3d::Constant(h);
    grid.origin_mm = box.min - Eigen::Vector3d::Constant(o.margin_mm);
    for (int a = 0; a < 3; ++a) {
        const double cells = std::ceil((box.max[a] - box.min[a] + 2 * o.margin_mm) / h);
        if (!(cells < 1e6)) return Error{ErrorCode::InvalidInput, "CBCT phantom: the grid would be absurdly large"};
        grid.dims[a] = int(cells) + 1;
    }
    auto volume_r = make_volume(grid, std::int16_t(o.hu.air), o.max_voxels);
    if (!volume_r)
        return Error{ErrorCode::InvalidInput, "CBCT phantom: " + volume_r.error().message + " (use a larger voxel_mm)"};
    Volume vol = std::move(*volume_r);
    if (progress.cancelled()) return Error{ErrorCode::Cancelled, "CBCT phantom cancelled"};
    progress.report(0.05, "CBCT: tooth distance field");

    auto tooth_sd_r = signed_distance_field(anatomy.tooth, scan_to_ct, grid);
    if (!tooth_sd_r) return tooth_sd_r.error();
    const std::vector<float>& tooth_sd = *tooth_sd_r;
    std::vector<float> pulp_sd;
    if (anatomy.pulp.n_faces() > 0) {
        auto pulp_r = signed_distance_field(anatomy.pulp, scan_to_ct, grid);
        if (!pulp_r) return pulp_r.error();
        pulp_sd = std::move(*pulp_r);
    }
    if (progress.cancelled()) return Error{ErrorCode::Cancelled, "CBCT phantom cancelled"};
    progress.report(0.4, "CBCT: tissues");

    // Landmarks of the bone and gingiva, in the scan frame.
    const Eigen::Vector2d centre = anatomy.axis_origin.head<2>();
    const AngularHeight cej(anatomy.cej, centre, anatomy.axis_origin.z());
    const AngularHeight ging(anatomy.gingival_margin.empty() ? anatomy.cej : anatomy.gingival_margin, centre,
                             anatomy.axis_origin.z() + o.gingiva_above_cej_mm);
    const double ging_offset = anatomy.gingival_margin.empty() ? o.gingiva_above_cej_mm : 0.0;
    BoundingBox scan_box = bounding_box(anatomy.tooth);
    const double ridge_cy = scan_box.center().y();
    const double ridge_half = 0.5 * scan_box.size().y() + o.bone_margin_mm;
    const double enamel_mm = anatomy.params.enamel_thickness_mm;
    const double enamel_limit = 2.0 * enamel_mm + 0.5;  // no enamel deeper than this: skip the rule

    auto enamel_at = [&](const Eigen::Vector3d& ps, double depth) {
        if (o.is_enamel) return o.is_enamel(ps, depth);
        if (depth > enamel_limit) return false;
        if (anatomy.shape) return depth < anatomy.enamel_thickness_at(ps);  // the generator's own rule
        const double above = ps.z() - cej.at(ps.head<2>());
        if (above <= 0) return false;
        return depth < enamel_mm * smoothstep01(above / std::max(o.enamel_taper_mm, 1e-6));
    };

    std::vector<float> value(vol.num_voxels());
    const int nx = grid.dims[0], ny = grid.dims[1], nz = grid.dims[2];
    const CbctTissueHu& t = o.hu;
    for (int k = 0; k < nz; ++k) {
        if (progress.cancelled()) return Error{ErrorCode::Cancelled, "CBCT phantom cancelled"};
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) {
                const std::size_t idx = grid.index(i, j, k);
                const Eigen::Vector3d pc = grid.origin_mm + h * Eigen::Vector3d(i, j, k);
                const Eigen::Vector3d ps = ct_to_scan * pc;
                const double sd = tooth_sd[idx];
                const double alpha = std::clamp(0.5 - sd / h, 0.0, 1.0);  // tooth fraction of the voxel

                double inside = 0, outside = 0;
                if (alpha > 0) {
                    const double depth = std::max(-sd, 0.0);
                    inside = enamel_at(ps, depth) ? t.enamel : t.dentin;
                    if (!pulp_sd.empty()) {
                        const double beta = std::clamp(0.5 - double(pulp_sd[idx]) / h, 0.0, 1.0);
                        inside = beta * t.pulp + (1 - beta) * inside;
                    }
                }
                if (alpha < 1) {
                    const Eigen::Vector2d xy = ps.head<2>();
                    const double crest = cej.at(xy) - o.crest_below_cej_mm;
                    const double lateral = ridge_half - std::abs(ps.y() - ridge_cy);  // > 0 inside the ridge
                    if (ps.z() < crest && lateral >= 0) {
                        if (sd <= o.pdl_width_mm) outside = t.pdl;
                        else if (lateral < o.cortical_mm || crest - ps.z() < o.cortical_mm) outside = t.cortical_bone;
                        else outside = t.cancellous_bone;
                    } else if (lateral >= -o.soft_tissue_mm && ps.z() < ging.at(xy) + ging_offset) {
                        outside = t.soft_tissue;
                    } else {
                        outside = t.air;
                    }
                }
                value[idx] = float(alpha * inside + (1 - alpha) * outside);
            }
        progress.report(0.4 + 0.4 * double(k + 1) / nz, "CBCT: tissues");
    }

    progress.report(0.8, "CBCT: blur and noise");
    gaussian_blur(value, grid.dims, o.blur_sigma_mm / h);
    if (progress.cancelled()) return Error{ErrorCode::Cancelled, "CBCT phantom cancelled"};
    NoiseRng rng(o.seed);
    for (std::size_t idx = 0; idx < value.size(); ++idx) {
        double v = value[idx];
        if (o.noise_hu > 0) v += o.noise_hu * rng.gaussian();
        vol.hu[idx] = std::int16_t(std::clamp(std::round(v), -32768.0, 32767.0));
    }
    progress.report(1.0, "CBCT: done");
    return vol;
}

}  // namespace crownprep::geo

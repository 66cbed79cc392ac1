// make_scan: the dental model scan of the sample molar.
//
// Construction: the tooth mesh is cut exactly along the gingival margin (the level set the
// anatomy's margin polyline comes from); its crown part is kept as is, so the scan's crown IS the
// tooth surface (plus noise). The gum is a height field over the xy annulus between the margin
// and a rounded-rectangle rim, built as rows of points on rays from the crown centre and zipped
// row to row; row 0 is the margin loop itself, so crown and gum share vertices and form one
// connected open mesh whose only boundary is the rim. The gum leaves the margin sloping down
// and out, which makes the concave crease a margin finder follows. Neighbour stumps are rounded
// bumps of that height field.

#include <algorithm>
#include <cmath>
#include <string>

#include "geometry/sample/molar.h"
#include "geometry/sample/molar_polygonize.h"
#include "geometry/sample/molar_random.h"
#include "geometry/sample/tooth_shape.h"
#include "geometry/sample/smooth_blend.h"

namespace crownprep::geo {
namespace {

using detail::smax;
using detail::smin;


struct RoundedRect {
    Eigen::Vector2d lo, hi;
    double radius;
    double sdf(const Eigen::Vector2d& p) const {
        const Eigen::Vector2d c = 0.5 * (lo + hi);
        const Eigen::Vector2d half = 0.5 * (hi - lo) - Eigen::Vector2d::Constant(radius);
        const Eigen::Vector2d q = (p - c).cwiseAbs() - half;
        return q.cwiseMax(0.0).norm() + std::min(std::max(q.x(), q.y()), 0.0) - radius;
    }
    // Distance from `c` (inside) to the rim along `dir` (unit), by bisection.
    double ray(const Eigen::Vector2d& c, const Eigen::Vector2d& dir) const {
        double t0 = 0.0, t1 = (hi - lo).norm();
        for (int i = 0; i < 48; ++i) {
            const double tm = 0.5 * (t0 + t1);
            (sdf(c + tm * dir) < 0 ? t0 : t1) = tm;
        }
        return 0.5 * (t0 + t1);
    }
};

// A neighbouring crown stump: a rounded, slightly cusped dome that rises out of the gum.
struct Stump {
    Eigen::Vector2d centre;
    double half_md, half_bl, base_z, top_z;
    std::vector<Eigen::Vector3d> cusps;  // x, y offset from centre, height of the bump
    double height(const Eigen::Vector2d& p) const {
        const Eigen::Vector2d d = p - centre;
        const double rho = std::hypot(d.x() / half_md, d.y() / half_bl);
        if (rho >= 1.0) return -1e9;
        const double profile = std::pow(1.0 - std::pow(rho, 4.0), 0.25);
        double bump = 0.0;
        for (const auto& c : cusps) {
            const double r2 = (d - c.head<2>()).squaredNorm();
            bump = std::max(bump, c.z() * std::exp(-r2 / 2.2));
        }
        return base_z + (top_z - base_z - 0.8) * profile + bump * std::sqrt(1.0 - rho * rho);
    }
};

}  // namespace

Result<TriMesh> make_scan(const MolarAnatomy& anatomy, const ScanOptions& options,
                          const Progress& progress) {
    if (!(options.edge_mm >= 0.03 && options.edge_mm <= 0.5))
        return make_error(
            ErrorCode::InvalidInput,
            "make_scan: edge_mm = " + std::to_string(options.edge_mm) + " outside [0.03, 0.5] mm");
    if (!(options.noise_mm >= 0.0 && options.noise_mm <= 0.2))
        return make_error(
            ErrorCode::InvalidInput,
            "make_scan: noise_mm = " + std::to_string(options.noise_mm) + " outside [0, 0.2] mm");
    if (anatomy.tooth.n_faces() == 0)
        return make_error(ErrorCode::InvalidInput,
                          "make_scan: the anatomy has no tooth mesh (run make_molar first)");
    const auto shape =
        anatomy.shape ? anatomy.shape : std::make_shared<const detail::ToothShape>(anatomy.params);
    const Eigen::Isometry3d to_local = anatomy.local_to_scan.inverse();
    auto cancelled = [] { return make_error(ErrorCode::Cancelled, "make_scan cancelled"); };
    progress.report(0.0, "crown");

    // 1. The crown: the tooth above the gingival margin (same level set as
    // anatomy.gingival_margin).
    const MeshArrays tooth = to_arrays(anatomy.tooth);
    std::vector<double> g(tooth.positions.size());
    for (std::size_t v = 0; v < g.size(); ++v) {
        const Eigen::Vector3d q = to_local * tooth.positions[v];
        g[v] = q.z() - shape->margin_z(q);
    }
    MeshArrays soup = detail::cut_positive(tooth, g);
    const auto loops = detail::boundary_loops(soup);
    if (loops.empty() || loops.front().size() < 16)
        return make_error(ErrorCode::InvalidInput,
                          "make_scan: the tooth mesh does not cross the gingival margin");
    const std::vector<std::uint32_t>& margin = loops.front();
    BoundingBox crown_box;
    for (const auto& p : soup.positions) crown_box.extend(p);

    // Polar samples of the margin about its centroid, unwrapped so the angle grows along the loop.
    Eigen::Vector2d centre = Eigen::Vector2d::Zero();
    for (std::uint32_t v : margin) centre += soup.positions[v].head<2>();
    centre /= static_cast<double>(margin.size());
    const std::size_t nm = margin.size();
    std::vector<double> m_phi(nm), m_rho(nm), m_z(nm);
    double phi0 = 0.0;
    for (std::size_t i = 0; i < nm; ++i) {
        const Eigen::Vector3d& p = soup.positions[margin[i]];
        const Eigen::Vector2d d = p.head<2>() - centre;
        const double a = std::atan2(d.y(), d.x());
        if (i == 0) {
            phi0 = a;
            m_phi[i] = 0.0;
        } else {
            double step =
                std::remainder(a - std::atan2(soup.positions[margin[i - 1]].y() - centre.y(),
                                              soup.positions[margin[i - 1]].x() - centre.x()),
                               2.0 * M_PI);
            m_phi[i] = m_phi[i - 1] + step;
        }
        m_rho[i] = d.norm();
        m_z[i] = p.z();
    }
    // Total winding including the closing edge (last → first): 2π for a counter-clockwise loop.
    const double closing = m_phi[nm - 1] + std::remainder(-m_phi[nm - 1], 2.0 * M_PI);
    if (std::abs(closing - 2.0 * M_PI) > 0.5)
        return make_error(ErrorCode::Internal,
                          "make_scan: the margin loop does not wind once counter-clockwise "
                          "around the crown (winding " +
                              std::to_string(closing) + " rad)");
    // Margin radius and height at any angle, by linear interpolation over the (sorted) samples.
    std::vector<std::size_t> order(nm);
    for (std::size_t i = 0; i < nm; ++i) order[i] = i;
    std::sort(order.begin(), order.end(),
              [&](std::size_t a, std::size_t b) { return m_phi[a] < m_phi[b]; });
    auto margin_at = [&](double rel) {  // rel in [0, 2π)
        auto it = std::lower_bound(order.begin(), order.end(), rel,
                                   [&](std::size_t i, double v) { return m_phi[i] < v; });
        const std::size_t hi = it == order.end() ? order.front() : *it;
        const std::size_t lo = it == order.begin() ? order.back() : *(it - 1);
        double plo = m_phi[lo], phi_hi = m_phi[hi];
        if (it == order.end()) phi_hi += 2.0 * M_PI;
        if (it == order.begin()) plo -= 2.0 * M_PI;
        const double t = phi_hi > plo ? std::clamp((rel - plo) / (phi_hi - plo), 0.0, 1.0) : 0.0;
        return Eigen::Vector2d((1 - t) * m_rho[lo] + t * m_rho[hi],
                               (1 - t) * m_z[lo] + t * m_z[hi]);
    };

    // 2. Gum patch extent and neighbour stumps.
    double z_margin_min = 1e9;
    for (double z : m_z) z_margin_min = std::min(z_margin_min, z);
    const double ridge_z = z_margin_min - 1.0;
    std::vector<Stump> stumps;
    RoundedRect rim{crown_box.min.head<2>() - Eigen::Vector2d(3.5, 2.6),
                    crown_box.max.head<2>() + Eigen::Vector2d(3.5, 2.6), 3.0};
    if (options.neighbours) {
        const double cy = centre.y();
        // Second premolar (mesial, +x) and second molar (distal): contacts ~0.1 mm apart at the
        // base.
        Stump premolar{
            {crown_box.max.x() + 0.12 + 3.5, cy}, 3.5, 3.9, ridge_z - 1.0, z_margin_min + 5.6,
            {{0.0, -1.2, 1.1}, {0.2, 1.6, 0.6}}};
        Stump molar2{{crown_box.min.x() - 0.12 - 5.1, cy},
                     5.1,
                     4.8,
                     ridge_z - 1.0,
                     z_margin_min + 6.0,
                     {{1.8, -1.8, 0.8}, {-1.6, -1.8, 0.7}, {1.8, 1.9, 0.9}, {-1.6, 1.9, 0.8}}};
        stumps = {premolar, molar2};
        rim.lo.x() = molar2.centre.x() - molar2.half_md - 1.8;
        rim.hi.x() = premolar.centre.x() + premolar.half_md + 1.8;
    }
    auto gum_z = [&](const Eigen::Vector2d& p, double d, double z_m) {
        const double near = z_m - 0.55 * d - 0.03 * d * d;
        const double dy = p.y() - centre.y();
        const double far = ridge_z - 0.07 * dy * dy;
        const double w = std::exp(-(d / 1.8) * (d / 1.8));
        double z = w * near + (1.0 - w) * far;
        for (const Stump& s : stumps) z = smax(z, s.height(p), 0.4);
        return z;
    };

    // 3. Rows from the margin (row 0) to the rim, zipped pairwise.
    const double edge = options.edge_mm;
    const int n_probe = 720;
    double mean_width = 0.0;
    std::vector<double> width(n_probe);
    for (int i = 0; i < n_probe; ++i) {
        const double rel = 2.0 * M_PI * i / n_probe, a = phi0 + rel;
        const Eigen::Vector2d dir(std::cos(a), std::sin(a));
        width[i] = std::max(rim.ray(centre, dir) - margin_at(rel).x(), 0.5);
        mean_width += width[i] / n_probe;
    }
    const int n_rows = std::max(4, static_cast<int>(std::ceil(1.3 * mean_width / edge)));
    auto row_u = [&](int k) { return std::pow(static_cast<double>(k) / n_rows, 1.25); };

    std::vector<std::uint32_t> prev_idx(margin.begin(), margin.end());
    std::vector<double> prev_phi(m_phi.begin(), m_phi.end());
    for (int k = 1; k <= n_rows; ++k) {
        if (progress.cancelled()) return cancelled();
        const double u = row_u(k);
        // Row length from the probes, then evenly spaced angles.
        double perim = 0.0;
        Eigen::Vector2d first, last;
        for (int i = 0; i <= n_probe; ++i) {
            const double rel = 2.0 * M_PI * i / n_probe, a = phi0 + rel;
            const double rho = margin_at(std::fmod(rel, 2.0 * M_PI)).x() + u * width[i % n_probe];
            const Eigen::Vector2d p = centre + rho * Eigen::Vector2d(std::cos(a), std::sin(a));
            if (i) perim += (p - last).norm();
            last = p;
        }
        const int n = std::max(16, static_cast<int>(std::lround(perim / (0.8 * edge))));
        std::vector<std::uint32_t> idx(n);
        std::vector<double> phi(n);
        for (int j = 0; j < n; ++j) {
            const double rel = 2.0 * M_PI * j / n, a = phi0 + rel;
            const Eigen::Vector2d dir(std::cos(a), std::sin(a));
            const Eigen::Vector2d mz = margin_at(rel);
            const double w = std::max(rim.ray(centre, dir) - mz.x(), 0.5);
            const double d = u * w;
            const Eigen::Vector2d p = centre + (mz.x() + d) * dir;
            idx[j] = static_cast<std::uint32_t>(soup.positions.size());
            phi[j] = rel;
            soup.positions.emplace_back(p.x(), p.y(), gum_z(p, d, mz.y()));
        }
        // Zip: advance along whichever row has the next smaller angle; orientation facing up.
        const std::size_t na = prev_idx.size(), nb = idx.size();
        std::size_t i = 0, j = 0;
        while (i < na || j < nb) {
            const double ang_a = i + 1 < na ? prev_phi[i + 1] : 2.0 * M_PI;
            const double ang_b = j + 1 < nb ? phi[j + 1] : 2.0 * M_PI;
            const std::uint32_t a0 = prev_idx[i % na], b0 = idx[j % nb];
            if (i < na && (j >= nb || ang_a <= ang_b)) {
                soup.triangles.push_back({a0, b0, prev_idx[(i + 1) % na]});
                ++i;
            } else {
                soup.triangles.push_back({a0, b0, idx[(j + 1) % nb]});
                ++j;
            }
        }
        prev_idx = std::move(idx);
        prev_phi = std::move(phi);
    }
    progress.report(0.8, "scanner noise");

    // 4. Scanner noise along the vertex normals.
    if (options.noise_mm > 0.0) {
        std::vector<Eigen::Vector3d> normal(soup.positions.size(), Eigen::Vector3d::Zero());
        for (const auto& t : soup.triangles) {
            const Eigen::Vector3d n = (soup.positions[t[1]] - soup.positions[t[0]])
                                          .cross(soup.positions[t[2]] - soup.positions[t[0]]);
            for (int m = 0; m < 3; ++m) normal[t[m]] += n;
        }
        detail::SampleRandom rng(options.seed ^ 0x5CA11EDull);
        for (std::size_t v = 0; v < soup.positions.size(); ++v) {
            const double nn = normal[v].norm();
            // Truncated at 3.5 sigma so that the crown provably stays within 4 sigma of the tooth.
            const double e = std::clamp(rng.normal(), -3.5, 3.5) * options.noise_mm;
            if (nn > 0) soup.positions[v] += (e / nn) * normal[v];
        }
    }

    MeshBuildStats stats;
    auto mesh = build_trimesh(soup, nullptr, &stats);
    if (!mesh) return mesh.error();
    if (stats.nonmanifold_faces_dropped)
        return make_error(ErrorCode::Internal,
                          "make_scan: " + std::to_string(stats.nonmanifold_faces_dropped) +
                              " gum faces would be non-manifold");
    progress.report(1.0, "done");
    return mesh;
}

}  // namespace crownprep::geo

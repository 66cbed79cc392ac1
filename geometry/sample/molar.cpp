#include "geometry/sample/molar.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "geometry/sample/molar_polygonize.h"
#include "geometry/sample/molar_random.h"
#include "geometry/sample/tooth_shape.h"

namespace crownprep::geo {
namespace {

// Grid cells of the polygonisers: ~0.1 mm mean edge on the tooth, finer on the thin canals.
constexpr double kToothCellMm = 0.2;
constexpr double kPulpCellMm = 0.14;
constexpr int kRelaxIterations = 3;

bool in_range(double v, double lo, double hi) {
    return std::isfinite(v) && v >= lo && v <= hi;
}

Result<void> validate(const MolarParams& p) {
    auto bad = [](const std::string& what) {
        return make_error(ErrorCode::InvalidInput, "molar parameters: " + what);
    };
    if (!in_range(p.mesiodistal_mm, 8.0, 14.0))
        return bad("mesiodistal_mm = " + std::to_string(p.mesiodistal_mm) + " outside [8, 14] mm");
    if (!in_range(p.buccolingual_mm, 7.5, 13.0))
        return bad("buccolingual_mm = " + std::to_string(p.buccolingual_mm) +
                   " outside [7.5, 13] mm");
    if (!in_range(p.crown_height_mm, 5.5, 9.5))
        return bad("crown_height_mm = " + std::to_string(p.crown_height_mm) +
                   " outside [5.5, 9.5] mm");
    if (!in_range(p.root_length_mm, 9.0, 18.0))
        return bad("root_length_mm = " + std::to_string(p.root_length_mm) + " outside [9, 18] mm");
    if (!in_range(p.crown_tilt_rad, -0.35, 0.35))
        return bad("crown_tilt_rad = " + std::to_string(p.crown_tilt_rad) +
                   " outside [-0.35, 0.35]");
    if (!in_range(p.crown_rotation_rad, -M_PI, M_PI))
        return bad("crown_rotation_rad = " + std::to_string(p.crown_rotation_rad) +
                   " outside [-pi, pi]");
    if (!in_range(p.enamel_thickness_mm, 0.3, 2.5))
        return bad("enamel_thickness_mm = " + std::to_string(p.enamel_thickness_mm) +
                   " outside [0.3, 2.5] mm");
    const bool all_zero = std::all_of(p.cusp_height_mm.begin(), p.cusp_height_mm.end(),
                                      [](double v) { return v == 0.0; });
    if (!all_zero) {
        for (int i = 0; i < 5; ++i)
            if (!in_range(p.cusp_height_mm[i], 0.5, 3.5))
                return bad("cusp_height_mm[" + std::to_string(i) +
                           "] = " + std::to_string(p.cusp_height_mm[i]) + " outside [0.5, 3.5] mm");
        const double hmax = *std::max_element(p.cusp_height_mm.begin(), p.cusp_height_mm.end());
        if (p.crown_height_mm - hmax < 3.0)
            return bad(
                "the fossa would sit less than 3 mm above the CEJ (crown_height_mm - max cusp "
                "height = " +
                std::to_string(p.crown_height_mm - hmax) + "); lower the cusps");
    }
    return {};
}

// The closed loop where the per-vertex field g crosses zero on `mesh` (longest loop).
std::vector<Eigen::Vector3d> level_loop(const MeshArrays& mesh, const std::vector<double>& g) {
    const MeshArrays part = detail::cut_positive(mesh, g);
    const auto loops = detail::boundary_loops(part);
    std::vector<Eigen::Vector3d> out;
    if (loops.empty()) return out;
    for (std::uint32_t v : loops.front()) {
        const Eigen::Vector3d& p = part.positions[v];
        if (out.empty() || (p - out.back()).norm() > 1e-4) out.push_back(p);
    }
    if (out.size() > 1 && (out.front() - out.back()).norm() <= 1e-4) out.pop_back();
    return out;
}

}  // namespace

MolarParams molar_params_from_seed(std::uint64_t seed) {
    MolarParams p;
    p.seed = seed;
    p.cusp_height_mm = detail::canonical_cusp_heights();
    if (seed == 1) return p;
    detail::SampleRandom rng(seed);
    p.mesiodistal_mm = rng.uniform(10.3, 11.8);
    p.buccolingual_mm = rng.uniform(9.5, 10.8);
    p.crown_height_mm = rng.uniform(6.8, 8.0);
    p.root_length_mm = rng.uniform(12.5, 14.5);
    for (double& h : p.cusp_height_mm) h *= rng.uniform(0.85, 1.15);
    p.crown_tilt_rad = rng.uniform(0.0, 8.0) * M_PI / 180.0;
    p.crown_rotation_rad = rng.uniform(-15.0, 15.0) * M_PI / 180.0;
    p.enamel_thickness_mm = rng.uniform(1.3, 1.8);
    return p;
}

double MolarAnatomy::enamel_thickness_at(const Eigen::Vector3d& p) const {
    const auto local_shape = shape ? shape : std::make_shared<const detail::ToothShape>(params);
    return local_shape->enamel_thickness(local_shape->local_to_scan().inverse() * p);
}

bool MolarAnatomy::above_cej(const Eigen::Vector3d& p) const {
    const auto local_shape = shape ? shape : std::make_shared<const detail::ToothShape>(params);
    const Eigen::Vector3d q = local_shape->local_to_scan().inverse() * p;
    return q.z() > local_shape->cej_z(q);
}

Result<MolarAnatomy> make_molar(const MolarParams& params, const Progress& progress) {
    if (auto ok = validate(params); !ok) return ok.error();
    MolarAnatomy anatomy;
    anatomy.params = params;
    auto shape = std::make_shared<const detail::ToothShape>(params);
    anatomy.shape = shape;
    anatomy.local_to_scan = shape->local_to_scan();
    const std::function<bool()> cancel = [&] { return progress.cancelled(); };
    auto cancelled = [] { return make_error(ErrorCode::Cancelled, "make_molar cancelled"); };

    progress.report(0.0, "tooth surface");
    const detail::ImplicitFn tooth_fn = [&](const Eigen::Vector3d& q) { return shape->tooth(q); };
    MeshArrays tooth =
        detail::polygonize(tooth_fn, shape->tooth_box(), kToothCellMm, kRelaxIterations, cancel);
    if (progress.cancelled()) return cancelled();
    progress.report(0.6, "pulp");
    const detail::ImplicitFn pulp_fn = [&](const Eigen::Vector3d& q) { return shape->pulp(q); };
    MeshArrays pulp = detail::polygonize(pulp_fn, shape->pulp_box(), kPulpCellMm, 2, cancel);
    if (progress.cancelled()) return cancelled();
    progress.report(0.8, "CEJ and margin");

    // CEJ and gingival margin: exact level sets on the tooth mesh (points on its edges).
    std::vector<double> g_cej(tooth.positions.size()), g_margin(tooth.positions.size());
    for (std::size_t v = 0; v < tooth.positions.size(); ++v) {
        const Eigen::Vector3d& q = tooth.positions[v];
        g_cej[v] = q.z() - shape->cej_z(q);
        g_margin[v] = q.z() - shape->margin_z(q);
    }
    std::vector<Eigen::Vector3d> cej = level_loop(tooth, g_cej);
    std::vector<Eigen::Vector3d> margin = level_loop(tooth, g_margin);
    if (cej.size() < 16 || margin.size() < 16)
        return make_error(ErrorCode::Internal,
                          "make_molar: CEJ or margin loop not found on the tooth mesh");

    // Landmarks a clinician finds on both CT and scan: the MB, DB and ML cusp tips (highest
    // vertex near each nominal tip) and the central fossa (lowest occlusal vertex near its
    // centre). The fossa lies ~2 mm below the tips, so the four are far from coplanar.
    const int cusp_ids[3] = {0, 1, 3};
    for (int l = 0; l < 3; ++l) {
        const Eigen::Vector3d tip = shape->cusp_tip(cusp_ids[l]);
        double best = -1e9;
        Eigen::Vector3d best_p = tip;
        for (const Eigen::Vector3d& q : tooth.positions) {
            if ((q.head<2>() - tip.head<2>()).squaredNorm() > 1.2 * 1.2) continue;
            if (q.z() > best) {
                best = q.z();
                best_p = q;
            }
        }
        anatomy.landmarks[l] = best_p;
    }
    {
        const Eigen::Vector2d fossa = shape->central_fossa();
        double best = 1e9;
        Eigen::Vector3d best_p(fossa.x(), fossa.y(), 0.0);
        for (const Eigen::Vector3d& q : tooth.positions) {
            // z > 1 keeps to the occlusal surface: below the fossa only the root trunk is there.
            if (q.z() < 1.0 || (q.head<2>() - fossa).squaredNorm() > 0.8 * 0.8) continue;
            if (q.z() < best) {
                best = q.z();
                best_p = q;
            }
        }
        anatomy.landmarks[3] = best_p;
    }

    // Into the scan frame.
    const Eigen::Isometry3d& T = anatomy.local_to_scan;
    for (auto& p : tooth.positions) p = T * p;
    for (auto& p : pulp.positions) p = T * p;
    for (auto& p : cej) p = T * p;
    for (auto& p : margin) p = T * p;
    for (auto& p : anatomy.landmarks) p = T * p;
    anatomy.cej = std::move(cej);
    anatomy.gingival_margin = std::move(margin);
    anatomy.axis_origin = T * Eigen::Vector3d::Zero();
    anatomy.axis_direction = (T.linear() * Eigen::Vector3d::UnitZ()).normalized();

    MeshBuildStats stats;
    auto tooth_mesh = build_trimesh(tooth, nullptr, &stats);
    if (!tooth_mesh) return tooth_mesh.error();
    if (stats.degenerate_faces_dropped || stats.nonmanifold_faces_dropped)
        return make_error(ErrorCode::Internal, "make_molar: tooth polygonisation lost " +
                                                   std::to_string(stats.nonmanifold_faces_dropped) +
                                                   " non-manifold faces");
    auto pulp_mesh = build_trimesh(pulp, nullptr, &stats);
    if (!pulp_mesh) return pulp_mesh.error();
    if (stats.degenerate_faces_dropped || stats.nonmanifold_faces_dropped)
        return make_error(ErrorCode::Internal, "make_molar: pulp polygonisation lost faces");
    anatomy.tooth = std::move(*tooth_mesh);
    anatomy.pulp = std::move(*pulp_mesh);
    progress.report(1.0, "done");
    return anatomy;
}

}  // namespace crownprep::geo

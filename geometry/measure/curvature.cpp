#include "geometry/measure/curvature.h"

#include <Eigen/Geometry>

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

namespace crownprep::geo {

Result<VertexCurvature> vertex_curvature(const TriMesh& mesh, const CurvatureOptions& options) {
    return vertex_curvature(to_arrays(mesh), options);
}

Result<VertexCurvature> vertex_curvature(const MeshArrays& m, const CurvatureOptions& options) {
    const std::size_t nv = m.num_vertices();
    if (nv == 0 || m.num_triangles() == 0)
        return make_error(ErrorCode::InvalidInput, "vertex_curvature: the mesh is empty");
    for (std::size_t i = 0; i < nv; ++i)
        if (!m.positions[i].allFinite())
            return make_error(ErrorCode::InvalidInput,
                              "vertex_curvature: vertex " + std::to_string(i) + " is not finite");

    std::vector<Eigen::Vector3d> hn(nv, Eigen::Vector3d::Zero());  // Σ (cot α + cot β)(x_i - x_j)
    std::vector<Eigen::Vector3d> normal(nv, Eigen::Vector3d::Zero());
    std::vector<double> area(nv, 0.0), angle(nv, 0.0);
    for (const auto& t : m.triangles) {
        const Eigen::Vector3d& a = m.positions[t[0]];
        const Eigen::Vector3d& b = m.positions[t[1]];
        const Eigen::Vector3d& c = m.positions[t[2]];
        const Eigen::Vector3d n = (b - a).cross(c - a);
        const double dbl_area = n.norm();
        if (!(dbl_area > 0.0)) continue;
        for (int k = 0; k < 3; ++k) {
            const std::uint32_t i = t[k], j = t[(k + 1) % 3], l = t[(k + 2) % 3];
            const Eigen::Vector3d eij = m.positions[j] - m.positions[i];
            const Eigen::Vector3d eil = m.positions[l] - m.positions[i];
            // Angle at i and the cotangent of it, which weighs the opposite edge (j, l).
            const double cosv = eij.dot(eil), sinv = eij.cross(eil).norm();
            angle[i] += std::atan2(sinv, cosv);
            const double cot = cosv / std::max(sinv, 1e-300);
            hn[j] += cot * (m.positions[j] - m.positions[l]);
            hn[l] += cot * (m.positions[l] - m.positions[j]);
            area[i] += dbl_area / 6.0;
            normal[i] += n;  // area-weighted
        }
    }
    // A directed edge without its twin marks both ends as boundary vertices.
    std::vector<char> boundary(nv, 0);
    {
        std::vector<std::vector<std::uint32_t>> out(nv);
        for (const auto& t : m.triangles)
            for (int k = 0; k < 3; ++k) out[t[k]].push_back(t[(k + 1) % 3]);
        for (std::size_t i = 0; i < nv; ++i)
            for (std::uint32_t j : out[i]) {
                bool twin = false;
                for (std::uint32_t k : out[j]) twin |= (k == i);
                if (!twin) boundary[i] = boundary[j] = 1;
            }
    }

    VertexCurvature c;
    c.mean.setZero(static_cast<Eigen::Index>(nv));
    c.gaussian.setZero(static_cast<Eigen::Index>(nv));
    for (std::size_t i = 0; i < nv; ++i) {
        if (area[i] <= 0.0 || boundary[i]) continue;
        const Eigen::Vector3d k = hn[i] / (2.0 * area[i]);  // = 2 H n
        const double len = normal[i].norm();
        const double sign = len > 0.0 && k.dot(normal[i]) < 0.0 ? -1.0 : 1.0;
        c.mean[static_cast<Eigen::Index>(i)] = 0.5 * sign * k.norm();
        c.gaussian[static_cast<Eigen::Index>(i)] = (2.0 * std::numbers::pi - angle[i]) / area[i];
    }

    // Neighbour lists for boundary fill-in and smoothing.
    std::vector<std::vector<std::uint32_t>> nbr(nv);
    for (const auto& t : m.triangles)
        for (int k = 0; k < 3; ++k) {
            nbr[t[k]].push_back(t[(k + 1) % 3]);
            nbr[t[k]].push_back(t[(k + 2) % 3]);
        }
    auto average = [&](Eigen::VectorXd& f, bool only_boundary) {
        Eigen::VectorXd g = f;
        for (std::size_t i = 0; i < nv; ++i) {
            if (only_boundary && !boundary[i]) continue;
            double s = only_boundary ? 0.0 : area[i] * f[static_cast<Eigen::Index>(i)];
            double w = only_boundary ? 0.0 : area[i];
            for (std::uint32_t j : nbr[i]) {
                if (only_boundary && boundary[j]) continue;
                s += area[j] * f[j];
                w += area[j];
            }
            if (w > 0.0) g[static_cast<Eigen::Index>(i)] = s / w;
        }
        f = std::move(g);
    };
    average(c.mean, true);
    average(c.gaussian, true);
    for (int it = 0; it < options.smoothing_iterations; ++it) {
        average(c.mean, false);
        average(c.gaussian, false);
    }
    const Eigen::ArrayXd disc = (c.mean.array().square() - c.gaussian.array()).max(0.0).sqrt();
    c.k_min = c.mean.array() - disc;
    c.k_max = c.mean.array() + disc;
    return c;
}

}  // namespace crownprep::geo

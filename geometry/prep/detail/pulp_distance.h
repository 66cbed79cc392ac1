#pragma once
// Internal to geometry/prep: signed distance to the pulp surface (< 0 inside the pulp), exact by
// closest point with an angle-weighted pseudonormal for the sign (Bærentzen & Aanæs 2005), and a
// trilinear grid of it in the axis frame for the per-vertex colour map of the live path.

#include <Eigen/Core>

#include <array>
#include <memory>
#include <vector>

#include "geometry/core/mesh.h"
#include "geometry/core/result.h"
#include "geometry/prep/detail/axis_frame.h"

namespace crownprep::geo {
class TriangleBvh;
}

namespace crownprep::geo::prep_detail {

class PulpDistance {
  public:
    /// \param pulp   closed pulp mesh (world)
    /// \param z_min  the grid starts at this height in the axis frame (below it nothing is cut)
    /// \param reach_mm  distances beyond this are reported as reach_mm (the grid's padding)
    /// Errors: InvalidInput (empty or open pulp mesh, non-finite coordinates).
    [[nodiscard]] static Result<PulpDistance> build(const TriMesh& pulp, const AxisFrame& frame,
                                                    double z_min, double reach_mm = 3.0,
                                                    double spacing_mm = 0.2);

    /// Exact signed distance (mm) from a world point to the pulp surface, < 0 inside.
    double exact(const Eigen::Vector3d& world) const;
    /// Trilinear from the grid (axis-frame point), clamped to [-reach, reach]; error ~spacing²/8
    /// times the surface curvature, larger near the pulp's medial axis.
    double approx(const Eigen::Vector3d& local) const;
    double spacing() const { return h_; }
    double reach() const { return reach_; }

    PulpDistance(PulpDistance&&) noexcept;
    PulpDistance& operator=(PulpDistance&&) noexcept;
    ~PulpDistance();

  private:
    PulpDistance();
    AxisFrame frame_;
    std::unique_ptr<TriangleBvh> bvh_;
    MeshArrays mesh_;
    std::vector<Eigen::Vector3d> face_n_, vert_n_;
    std::vector<std::array<Eigen::Vector3d, 3>> edge_n_;  ///< per face, edge (k, k+1)
    Eigen::Vector3d lo_ = Eigen::Vector3d::Zero();
    double h_ = 0.2, reach_ = 3.0;
    int nx_ = 0, ny_ = 0, nz_ = 0;
    std::vector<float> grid_;
};

}  // namespace crownprep::geo::prep_detail

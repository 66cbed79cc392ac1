#include "geometry/registration/rigid_fit.h"

#include <Eigen/SVD>

#include <algorithm>
#include <cmath>

namespace crownprep::geo {

Eigen::Isometry3d fit_rigid_transform(const std::vector<Eigen::Vector3d>& moving,
                                      const std::vector<Eigen::Vector3d>& fixed,
                                      const std::vector<double>& weights) {
    const std::size_t n = std::min(moving.size(), fixed.size());
    double wsum = 0.0;
    Eigen::Vector3d cm = Eigen::Vector3d::Zero(), cf = Eigen::Vector3d::Zero();
    for (std::size_t i = 0; i < n; ++i) {
        const double w = weights.empty() ? 1.0 : weights[i];
        wsum += w;
        cm += w * moving[i];
        cf += w * fixed[i];
    }
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    if (!(wsum > 0.0)) return T;
    cm /= wsum;
    cf /= wsum;
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();  // cross-covariance sum w (m - cm)(f - cf)^T
    for (std::size_t i = 0; i < n; ++i) {
        const double w = weights.empty() ? 1.0 : weights[i];
        H.noalias() += w * (moving[i] - cm) * (fixed[i] - cf).transpose();
    }
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const Eigen::Matrix3d& U = svd.matrixU();
    const Eigen::Matrix3d& V = svd.matrixV();
    Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
    if ((V * U.transpose()).determinant() < 0.0) D(2, 2) = -1.0;  // reflection -> rotation
    const Eigen::Matrix3d R = V * D * U.transpose();
    T.linear() = R;
    T.translation() = cf - R * cm;
    return T;
}

double rotation_angle_between(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
    const Eigen::Matrix3d R = a.linear().transpose() * b.linear();
    // atan2(|sin|, cos) from the skew and trace parts: accurate for tiny angles too.
    const Eigen::Vector3d s(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1));
    return std::atan2(0.5 * s.norm(), 0.5 * (R.trace() - 1.0));
}

}  // namespace crownprep::geo

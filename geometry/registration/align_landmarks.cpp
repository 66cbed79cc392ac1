#include "geometry/registration/align_landmarks.h"

#include <Eigen/Eigenvalues>

#include <algorithm>

#include <cmath>
#include <cstdio>
#include <string>

#include "geometry/registration/rigid_fit.h"

namespace crownprep::geo {

namespace {

std::string mm(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.1f mm", v);
    return buf;
}

Result<void> check_set(const std::vector<Eigen::Vector3d>& pts, const char* name,
                       const LandmarkOptions& opt) {
    for (std::size_t i = 0; i < pts.size(); ++i)
        if (!pts[i].allFinite())
            return make_error(ErrorCode::InvalidInput,
                              std::string(name) + " point " + std::to_string(i + 1) +
                                  " is not a finite coordinate; pick it again");
    for (std::size_t j = 1; j < pts.size(); ++j)
        for (std::size_t i = 0; i < j; ++i)
            if ((pts[i] - pts[j]).norm() < opt.min_separation_mm)
                return make_error(ErrorCode::InvalidInput,
                                  std::string(name) + " point " + std::to_string(j + 1) +
                                      " duplicates point " + std::to_string(i + 1) +
                                      "; pick a different point");
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (const auto& p : pts) c += p;
    c /= static_cast<double>(pts.size());
    // Singular values of the centred #N by 3 matrix = square roots of the scatter's eigenvalues.
    Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
    for (const auto& p : pts) S.noalias() += (p - c) * (p - c).transpose();
    const Eigen::Vector3d lambda =
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(S, Eigen::EigenvaluesOnly).eigenvalues();
    const double s1 = std::sqrt(std::max(lambda(2), 0.0)), s2 = std::sqrt(std::max(lambda(1), 0.0));
    if (!(s1 > 0.0) || s2 / s1 < opt.min_spread_ratio)
        return make_error(
            ErrorCode::InvalidInput,
            std::string(name) + " points are nearly collinear; pick a point away from the line");
    return {};
}

}  // namespace

Result<Eigen::Isometry3d> align_landmarks(const std::vector<Eigen::Vector3d>& moving,
                                          const std::vector<Eigen::Vector3d>& fixed,
                                          LandmarkReport* report, const LandmarkOptions& opt) {
    if (moving.size() != fixed.size())
        return make_error(ErrorCode::InvalidInput,
                          "moving has " + std::to_string(moving.size()) + " points but fixed has " +
                              std::to_string(fixed.size()) + "; pick the same number on both");
    if (moving.size() < 3)
        return make_error(ErrorCode::InvalidInput, "need at least 3 point pairs, got " +
                                                       std::to_string(moving.size()) + "; pick " +
                                                       std::to_string(3 - moving.size()) + " more");
    if (auto r = check_set(moving, "moving", opt); !r) return r.error();
    if (auto r = check_set(fixed, "fixed", opt); !r) return r.error();

    // A rigid motion keeps distances: the pair with the largest total disagreement is the
    // suspect pick. It is reported, not refused: ICP corrects sloppy starts.
    const std::size_t n = moving.size();
    auto mismatch = [&](std::size_t i, std::size_t j) {
        return std::abs((moving[i] - moving[j]).norm() - (fixed[i] - fixed[j]).norm());
    };
    int worst = -1;
    double worst_sum = 0.0, max_mismatch = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
        double sum = 0.0;
        bool exceeds = false;
        for (std::size_t j = 0; j < n; ++j) {
            if (i == j) continue;
            const double d = mismatch(i, j);
            sum += d;
            max_mismatch = std::max(max_mismatch, d);
            exceeds = exceeds || d > opt.max_distance_mismatch_mm;
        }
        if (exceeds && sum > worst_sum) {
            worst_sum = sum;
            worst = static_cast<int>(i);
        }
    }
    std::string warning;
    if (worst >= 0) {
        const auto i = static_cast<std::size_t>(worst);
        std::size_t jmax = 0;
        double dmax = -1.0;
        for (std::size_t j = 0; j < n; ++j) {
            if (j == i) continue;
            if (mismatch(i, j) > dmax) {
                dmax = mismatch(i, j);
                jmax = j;
            }
        }
        warning = "pair " + std::to_string(i + 1) + " disagrees: distance to pair " +
                  std::to_string(jmax + 1) + " is " + mm((moving[i] - moving[jmax]).norm()) +
                  " on moving, " + mm((fixed[i] - fixed[jmax]).norm()) +
                  " on fixed; aligned anyway (ICP refines it), pick pair " + std::to_string(i + 1) +
                  " again if the result is off";
    }

    const Eigen::Isometry3d T = fit_rigid_transform(moving, fixed);
    if (report) {
        report->residuals_mm.assign(n, 0.0);
        double ss = 0.0;
        report->max_residual_mm = 0.0;
        report->worst_pair = 0;
        for (std::size_t i = 0; i < n; ++i) {
            const double r = (T * moving[i] - fixed[i]).norm();
            report->residuals_mm[i] = r;
            ss += r * r;
            if (r > report->max_residual_mm) {
                report->max_residual_mm = r;
                report->worst_pair = static_cast<int>(i);
            }
        }
        report->rms_mm = std::sqrt(ss / static_cast<double>(n));
        report->inconsistent_pair = worst;
        report->max_distance_mismatch_mm = max_mismatch;
        report->warnings.clear();
        if (!warning.empty()) report->warnings.push_back(warning);
    }
    return T;
}

}  // namespace crownprep::geo

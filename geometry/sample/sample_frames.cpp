#include "geometry/sample/sample_frames.h"

#include <cmath>

#include "geometry/sample/molar_random.h"

namespace crownprep::geo {

Eigen::Isometry3d sample_ct_to_scan(std::uint64_t seed) {
    detail::SampleRandom rng(seed * 7919u + 17u);
    // Rotation about a tilted axis by 10-30 degrees (sign varies).
    Eigen::Vector3d axis(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(0.3, 1));
    axis.normalize();
    double angle = rng.uniform(10.0, 30.0) * M_PI / 180.0;
    if (rng.uniform() < 0.5) angle = -angle;
    Eigen::Isometry3d scan_to_ct = Eigen::Isometry3d::Identity();
    scan_to_ct.rotate(Eigen::AngleAxisd(angle, axis));
    // A lower left first molar in DICOM LPS: patient left (+x), anterior (-y), below the skull
    // base.
    scan_to_ct.pretranslate(Eigen::Vector3d(24.0 + rng.uniform(-4, 4), -18.0 + rng.uniform(-4, 4),
                                            -62.0 + rng.uniform(-4, 4)));
    return scan_to_ct.inverse();
}

}  // namespace crownprep::geo

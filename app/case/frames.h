#pragma once
// The two coordinate frames of a case, as types, so a point cannot be stored in the wrong one.
//
//   scan frame  the dental model scan's coordinates (mm). Every stored point, mesh and axis of a
//               plan is in this frame unless its type says otherwise (DESIGN.md).
//   CT frame    the CBCT's patient coordinates (DICOM LPS, mm): the CT tooth, the segmentation
//               seed and the CT side of the registration pairs, which exist before the two frames
//               are related.
//
// The registration's ct_to_scan relates them; Frames holds it and is the one place that converts.

#include <Eigen/Geometry>

namespace crownprep::app {

enum class Frame { Scan, Ct };

/// A point (mm) in frame F. Explicit: `ScanPoint{p}` states the frame where it is made.
template <Frame F>
struct FramedPoint {
    Eigen::Vector3d mm = Eigen::Vector3d::Zero();
    bool operator==(const FramedPoint&) const = default;
};
using ScanPoint = FramedPoint<Frame::Scan>;
using CtPoint = FramedPoint<Frame::Ct>;

/// Conversions between the frames through the current registration (identity until registered).
struct Frames {
    Eigen::Isometry3d ct_to_scan = Eigen::Isometry3d::Identity();

    ScanPoint to_scan(const CtPoint& p) const { return ScanPoint{ct_to_scan * p.mm}; }
    CtPoint to_ct(const ScanPoint& p) const { return CtPoint{ct_to_scan.inverse() * p.mm}; }
};

}  // namespace crownprep::app

#pragma once
// The planning workflow's state in the window, one struct per tool (DESIGN.md stages): CBCT
// slices and segmentation, registration and fusion, margin, long axis. Plain data edited by the
// panels; the viewer runs the work (worker-thread jobs, live margin updates, animations).

#include <Eigen/Geometry>

#include <array>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "geometry/volume/volume.h"

namespace crownprep::geo {
class MarginTracer;
}

namespace crownprep::gui {

/// What a left click in the 3-D view does.
enum class Tool { View, Cbct, Register, Margin, Axis };

const char* to_string(Tool t);

/// Names of the objects the workflow creates, so tools find each other's results.
inline constexpr const char* kScanObject = "scan";
inline constexpr const char* kCtToothObject = "CT tooth";
inline constexpr const char* kScanCrownObject = "scan crown";
inline constexpr const char* kGingivaObject = "gingiva";
inline constexpr const char* kFusedObject = "fused tooth";

/// Fit-command argument that frames the CBCT volume instead of an object.
inline constexpr const char* kFitCbct = "@cbct";

/// Window/level presets (HU).
struct WindowPreset {
    const char* name;
    float window, level;
};
inline constexpr WindowPreset kWindowPresets[] = {
    {"Teeth", 4000.0f, 1400.0f},
    {"Bone", 2500.0f, 500.0f},
    {"Soft tissue", 400.0f, 40.0f},
};

struct CbctState {
    std::shared_ptr<const geo::Volume> volume;  ///< CT patient frame (mm)
    std::filesystem::path folder;
    std::array<int, 3> slice{0, 0, 0};  ///< per geo::SliceAxis (axial k, coronal j, sagittal i)
    float window = 4000.0f, level = 1400.0f;
    bool planes_in_3d = true;
    bool overlay_scan = true;   ///< the scan's contour (through the registration)
    bool overlay_tooth = true;  ///< the segmented CT tooth's contour
    bool show_panes = true;
    bool volume_render = false;           ///< ray-marched volume in the 3-D view
    int volume_preset = 0;                ///< render::VolumePreset
    float volume_opacity = 1.0f;
    double iso_hu = 1000.0;
    std::optional<Eigen::Vector3d> seed;                    ///< segmentation seed, CT patient mm
    std::array<unsigned, 3> textures{0, 0, 0};              ///< GL names, owned by the viewer
    std::array<int, 3> image_w{0, 0, 0}, image_h{0, 0, 0};  ///< pixels per pane
    std::array<float, 3> pixel_mm_u{1, 1, 1}, pixel_mm_v{1, 1, 1};
    /// Contours per pane as segment end-point pairs in slice pixel coordinates.
    std::array<std::vector<Eigen::Vector2f>, 3> scan_contour, tooth_contour;
    int drawn_revision = 0;  ///< the revision the textures and contours show
    /// A click in a pane (axis, u, v in slice pixels), run by the controller on the next frame.
    struct SliceClick {
        int axis;
        double u, v;
    };
    std::optional<SliceClick> pending_click;
    /// Bumped whenever slices, window or overlays must be redrawn.
    int revision = 1;
};

struct RegistrationState {
    std::vector<Eigen::Vector3d> ct_points;    ///< on the CT tooth, CT frame (mm)
    std::vector<Eigen::Vector3d> scan_points;  ///< on the scan, scan frame (mm)
    Eigen::Isometry3d ct_to_scan = Eigen::Isometry3d::Identity();
    bool registered = false;
    double landmark_rms_mm = 0, icp_rms_mm = 0, overlap = 0;
    double normal_offset_mm = 0;  ///< CT surface offset ICP fitted (scan crown onto CT)
    int iterations = 0;
    /// ICP iterates, played back one per few frames after a run ("animated ICP").
    std::vector<Eigen::Isometry3d> history;
    int history_frame = -1;  ///< >= 0 while playing
    int frames_per_step = 4;
    int frame_counter = 0;
    bool show_deviation = true;
    float deviation_range_mm = 0.25f;
    float deviation_tolerance_mm = 0.03f;
    /// Deviation statistics of the object that carries the map (mm; over vertices with data).
    std::string deviation_object;
    double deviation_mean_mm = 0, deviation_max_mm = 0;
    std::size_t deviation_vertices = 0;
};

struct MarginState {
    std::string object = kScanObject;      ///< the mesh the margin is traced on
    std::vector<Eigen::Vector3d> picks;    ///< in order around the tooth, object frame (mm)
    std::vector<Eigen::Vector3d> loop;     ///< traced closed loop (empty until >= 3 picks)
    std::vector<Eigen::Vector3d> preview;  ///< live path from the last pick to the cursor
    std::string error;                     ///< why the last trace failed, if it did
    double last_update_ms = 0;             ///< the last trace's time (live feel)
    double length_mm = 0;
    bool live_preview = true;
    bool dirty = false;                         ///< picks changed: re-trace
    std::shared_ptr<geo::MarginTracer> tracer;  ///< built off-thread for `object`
    std::string tracer_object;
};

struct AxisState {
    std::string object;                     ///< tooth the axis is computed on
    std::optional<Eigen::Vector3d> origin;  ///< geodesic origin on the crown, object frame
    int layers = 10;
    std::vector<Eigen::Vector3d> centres;
    Eigen::Vector3d axis_origin = Eigen::Vector3d::Zero(),
                    axis_direction = Eigen::Vector3d::UnitZ();
    bool has_axis = false;
    double angle_to_truth_deg = -1;  ///< sample cases only
};

/// A point the user can grab: a margin pick or a registration pick on either mesh.
struct HandleRef {
    enum Set { None, Margin, RegistrationCt, RegistrationScan } set = None;
    int index = -1;
    bool valid() const { return set != None && index >= 0; }
    bool operator==(const HandleRef&) const = default;
};

struct Workflow {
    Tool tool = Tool::View;
    HandleRef hovered;   ///< handle under the cursor (highlighted; right-click deletes it)
    HandleRef dragging;  ///< handle being dragged
    CbctState cbct;
    RegistrationState registration;
    MarginState margin;
    AxisState axis;
    /// From the sample's truth.json when present: for on-screen accuracy read-outs.
    std::optional<Eigen::Isometry3d> truth_ct_to_scan;
    std::optional<Eigen::Vector3d> truth_axis_direction;
};

}  // namespace crownprep::gui

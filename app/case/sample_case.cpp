#include "app/case/sample_case.h"

#include <fstream>

#include <nlohmann/json.hpp>

#include <cmath>
#include <system_error>

#include "app/case/case_file.h"
#include "geometry/io/atomic_file.h"
#include "geometry/io/in_flight_writes.h"
#include "geometry/io/mesh_io.h"
#include "geometry/sample/cbct_phantom.h"
#include "geometry/sample/molar.h"
#include "geometry/sample/molar_random.h"
#include "geometry/sample/sample_frames.h"
#include "geometry/volume/dicom_series.h"

namespace crownprep::app {
namespace fs = std::filesystem;
using geo::Error;
using geo::ErrorCode;
using geo::Result;

namespace {

nlohmann::json point_json(const Eigen::Vector3d& p) { return {p.x(), p.y(), p.z()}; }

nlohmann::json matrix_json(const Eigen::Matrix4d& m) {
    nlohmann::json rows = nlohmann::json::array();
    for (int r = 0; r < 4; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
    return rows;
}

// A deterministic small offset, as if a clinician had clicked near the true point.
Eigen::Vector3d jitter(geo::detail::SampleRandom& rng, double radius_mm) {
    return {rng.uniform(-radius_mm, radius_mm), rng.uniform(-radius_mm, radius_mm),
            rng.uniform(-radius_mm, radius_mm)};
}

}  // namespace

Eigen::Isometry3d sample_ct_to_scan(std::uint64_t seed) { return geo::sample_ct_to_scan(seed); }

Result<SampleCaseSummary> generate_sample_case(const fs::path& dir, std::uint64_t seed, bool overwrite,
                                               const geo::Progress& progress) {
    std::error_code ec;
    if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
        return Error{ErrorCode::Io, "'" + dir.string() + "' exists and is not a folder"};
    if (fs::is_directory(dir, ec) && !fs::is_empty(dir, ec) && !overwrite)
        return Error{ErrorCode::Io, "'" + dir.string() +
                                        "' is not empty; choose another folder or pass --force"};
    const fs::path abs_dir = fs::absolute(dir, ec).lexically_normal();
    const fs::path parent = abs_dir.parent_path();
    fs::create_directories(parent, ec);
    if (ec) return Error{ErrorCode::Io, "cannot create '" + parent.string() + "': " + ec.message()};

    fs::path tmp = abs_dir;
    tmp += ".partial";
    const geo::InFlightPath in_flight(tmp);
    fs::remove_all(tmp, ec);
    fs::create_directories(tmp, ec);
    if (ec) return Error{ErrorCode::Io, "cannot create '" + tmp.string() + "': " + ec.message()};
    auto cleanup_on_error = [&](Error e) {
        fs::remove_all(tmp, ec);
        return e;
    };
    auto stage = [&](double lo, double hi) {
        geo::Progress p;
        p.cancel = progress.cancel;
        if (progress.on_progress)
            p.on_progress = [&progress, lo, hi](double f, std::string_view phase) {
                progress.report(lo + (hi - lo) * f, phase);
            };
        return p;
    };

    progress.report(0.0, "tooth");
    const geo::MolarParams params = geo::molar_params_from_seed(seed);
    auto anatomy = geo::make_molar(params, stage(0.0, 0.3));
    if (!anatomy) return cleanup_on_error(anatomy.error());
    progress.report(0.3, "scan");
    geo::ScanOptions scan_options;
    scan_options.seed = seed;
    auto scan = geo::make_scan(*anatomy, scan_options, stage(0.3, 0.5));
    if (!scan) return cleanup_on_error(scan.error());

    const Eigen::Isometry3d ct_to_scan = sample_ct_to_scan(seed);
    const Eigen::Isometry3d scan_to_ct = ct_to_scan.inverse();
    progress.report(0.5, "CBCT");
    geo::CbctPhantomOptions cbct_options;
    cbct_options.seed = seed;
    auto volume = geo::synthesize_cbct(*anatomy, scan_to_ct, cbct_options, stage(0.5, 0.85));
    if (!volume) return cleanup_on_error(volume.error());
    if (progress.cancelled()) return cleanup_on_error(Error{ErrorCode::Cancelled, "cancelled"});

    progress.report(0.85, "writing");
    if (auto r = geo::write_mesh(tmp / "tooth_truth.stl", anatomy->tooth); !r) return cleanup_on_error(r.error());
    if (auto r = geo::write_mesh(tmp / "scan.stl", *scan); !r) return cleanup_on_error(r.error());
    geo::DicomWriteOptions dicom_options;
    dicom_options.uid_seed = seed + 1;  // deterministic UIDs: same seed, same files
    if (auto r = geo::write_dicom_series(tmp / "cbct", *volume, dicom_options); !r)
        return cleanup_on_error(r.error());

    // Ground truth, in the frames truth.json documents.
    nlohmann::json truth;
    truth["seed"] = seed;
    truth["generator"] = kSampleGeneratorVersion;
    truth["ct_to_scan"] = matrix_json(ct_to_scan.matrix());
    nlohmann::json margin = nlohmann::json::array();
    for (const auto& p : anatomy->gingival_margin) margin.push_back(point_json(p));
    truth["margin"] = margin;
    truth["axis"] = {{"origin", point_json(anatomy->axis_origin)},
                     {"direction", point_json(anatomy->axis_direction.normalized())}};
    nlohmann::json lm_scan = nlohmann::json::array(), lm_ct = nlohmann::json::array();
    for (const auto& p : anatomy->landmarks) {
        lm_scan.push_back(point_json(p));
        lm_ct.push_back(point_json(scan_to_ct * p));
    }
    truth["landmarks"] = {{"scan", lm_scan}, {"ct", lm_ct}};
    truth["voxel_mm"] = volume->spacing_mm.x();
    truth["morphology"] = {{"mesiodistal_mm", params.mesiodistal_mm},
                           {"buccolingual_mm", params.buccolingual_mm},
                           {"crown_height_mm", params.crown_height_mm},
                           {"root_length_mm", params.root_length_mm},
                           {"crown_tilt_deg", params.crown_tilt_rad * 180.0 / M_PI},
                           {"crown_rotation_deg", params.crown_rotation_rad * 180.0 / M_PI}};
    if (auto r = geo::write_text_atomically(tmp / "truth.json", truth.dump(2) + "\n"); !r)
        return cleanup_on_error(r.error());

    // The case a clinician would have after picking: landmark pairs and margin points placed
    // near the truth (within 0.3 mm), so `crownprep run case.json` can replay the pipeline.
    geo::detail::SampleRandom rng(seed ^ 0xC0FFEEull);
    Case c;
    c.name = "Sample lower left first molar (seed " + std::to_string(seed) + ")";
    c.inputs.scan = tmp / "scan.stl";
    c.inputs.cbct = tmp / "cbct";
    c.inputs.truth = tmp / "truth.json";
    c.outputs.dir = tmp / "out";
    for (const auto& p : anatomy->landmarks) {
        c.picks.registration_scan.push_back(ScanPoint{p + jitter(rng, 0.3)});
        c.picks.registration_ct.push_back(CtPoint{scan_to_ct * (p + jitter(rng, 0.3))});
    }
    const auto& m = anatomy->gingival_margin;
    const std::size_t picks = 8;
    for (std::size_t i = 0; i < picks && !m.empty(); ++i)
        c.picks.margin.push_back(ScanPoint{m[i * m.size() / picks]});
    // Geodesic origin for the long axis: the central fossa, on the crown surface.
    c.picks.axis_origin = ScanPoint{anatomy->landmarks[3]};
    c.picks.segmentation_seed =
        CtPoint{scan_to_ct * (anatomy->axis_origin + 3.0 * anatomy->axis_direction)};
    if (auto r = save_case(c, tmp / "case.json"); !r) return cleanup_on_error(r.error());

    // Swap the finished folder into place (no stop between the renames).
    const auto placing = geo::lock_placement();
    if (fs::exists(abs_dir, ec)) {
        fs::path old = abs_dir;
        old += ".old";
        fs::remove_all(old, ec);
        fs::rename(abs_dir, old, ec);
        if (ec) return cleanup_on_error(Error{ErrorCode::Io, "cannot replace '" + abs_dir.string() + "': " + ec.message()});
        fs::rename(tmp, abs_dir, ec);
        if (ec) {
            fs::rename(old, abs_dir, ec);
            return cleanup_on_error(Error{ErrorCode::Io, "cannot move the new sample into '" + abs_dir.string() + "'"});
        }
        fs::remove_all(old, ec);
    } else {
        fs::rename(tmp, abs_dir, ec);
        if (ec) return cleanup_on_error(Error{ErrorCode::Io, "cannot move the new sample into '" + abs_dir.string() + "': " + ec.message()});
    }
    progress.report(1.0, "done");

    SampleCaseSummary s;
    s.case_file = abs_dir / "case.json";
    s.tooth_triangles = anatomy->tooth.n_faces();
    s.scan_triangles = scan->n_faces();
    s.cbct_dims = volume->dims;
    s.voxel_mm = volume->spacing_mm.x();
    s.ct_to_scan = ct_to_scan;
    return s;
}

bool is_current_sample(const std::filesystem::path& dir) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(dir / "case.json", ec)) return false;
    std::ifstream in(dir / "truth.json");
    if (!in) return false;
    try {
        const nlohmann::json truth = nlohmann::json::parse(in);
        return truth.value("generator", 0) == kSampleGeneratorVersion;
    } catch (const std::exception&) {
        return false;  // unreadable: regenerate
    }
}

}  // namespace crownprep::app

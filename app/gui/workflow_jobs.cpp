#include "app/gui/workflow_jobs.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "app/gui/app_state.h"
#include "geometry/axis/long_axis.h"
#include "geometry/cut/cut_along_polyline.h"
#include "geometry/deform/fuse_ct_with_scan.h"
#include "geometry/geodesic/heat_geodesics.h"
#include "geometry/margin/margin_tracer.h"
#include "geometry/registration/align_icp.h"
#include "geometry/registration/align_landmarks.h"
#include "geometry/volume/segmentation.h"
#include "render/render_scene.h"

namespace crownprep::gui {

namespace {

std::string mm(double v, int digits = 3) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.*f", digits, v);
    return buf;
}

geo::Result<LoadOutcome> cancelled() {
    return geo::make_error(geo::ErrorCode::Cancelled, "cancelled");
}

}  // namespace

LoadedObject make_loaded_object(std::string name, geo::TriMesh mesh, const glm::vec3& color,
                                bool soft_tissue) {
    LoadedObject obj;
    obj.name = std::move(name);
    geo::MeshArrays arrays = geo::to_arrays(mesh);
    obj.bvh = std::make_shared<geo::TriangleBvh>(arrays);
    obj.gpu = render::prepare_mesh_data(arrays);
    obj.mesh = std::make_shared<geo::TriMesh>(std::move(mesh));
    obj.color = color;
    obj.is_soft_tissue = soft_tissue;
    return obj;
}

LoadWork segmentation_work(std::shared_ptr<const geo::Volume> volume, Eigen::Vector3d seed,
                           double iso_hu) {
    return [volume, seed, iso_hu](const geo::Progress& p) -> geo::Result<LoadOutcome> {
        geo::SegmentationOptions opt;
        opt.iso_hu = iso_hu;
        opt.smooth_iterations = 4;
        LoadOutcome out;
        const auto t0 = std::chrono::steady_clock::now();
        auto mesh = geo::segment_tooth(*volume, seed, opt, p, &out.report);
        if (!mesh) return mesh.error();
        if (p.cancelled()) return cancelled();
        const double s =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        const std::size_t faces = mesh->n_faces();
        out.objects.push_back(
            make_loaded_object(kCtToothObject, std::move(*mesh), render::kEnamelIvory, false));
        out.replace_scene = false;
        out.replace_same_name = true;
        out.label = "CT tooth";
        out.apply = [seed, faces, s](AppState& st) {
            st.flow.cbct.seed = seed;
            st.flow.cbct.revision++;
            st.log.info("segmented the CT tooth: " + std::to_string(faces) + " triangles in " +
                        mm(s, 2) + " s (seed " + mm(seed.x(), 2) + ", " + mm(seed.y(), 2) + ", " +
                        mm(seed.z(), 2) + " mm)");
            if (auto* o = st.find(kCtToothObject)) {
                o->to_world = st.flow.registration.ct_to_scan;
                o->visible = true;
            }
        };
        return out;
    };
}

LoadWork registration_work(std::shared_ptr<const geo::TriMesh> ct_tooth,
                           std::shared_ptr<const geo::TriMesh> fixed, bool fixed_is_crown,
                           std::vector<Eigen::Vector3d> ct_points,
                           std::vector<Eigen::Vector3d> scan_points) {
    return [=](const geo::Progress& p) -> geo::Result<LoadOutcome> {
        p.report(0.05, "aligning the picked points");
        geo::LandmarkReport lm;
        auto initial = geo::align_landmarks(ct_points, scan_points, &lm);
        if (!initial) return initial.error();
        p.report(0.2, "refining by ICP");
        geo::IcpOptions icp;
        icp.exact_closest_point = true;
        icp.record_history = true;
        geo::Result<geo::IcpResult> r = geo::IcpResult{};
        if (fixed_is_crown) {
            // The scan crown lies entirely on the CT tooth, not the other way round (the CT has
            // roots): pairing crown points with the CT avoids the pile-up of root pairs at the
            // crown's edge, and one fitted normal offset absorbs the CT surface's iso bias.
            icp.estimate_normal_offset = true;
            icp.sample_stride = 1;
            r = geo::align_icp(*fixed, *ct_tooth, initial->inverse(), icp, p);
            if (r) {
                r->moving_to_fixed = r->moving_to_fixed.inverse();
                for (auto& t : r->history) t = t.inverse();
            }
        } else {
            // Against the whole scan the gum is extra: trim to the overlap.
            icp.trim_fraction = 0.6;
            // ~10k samples keep a run under a second or two on a chairside laptop.
            icp.sample_stride = std::max(1, static_cast<int>(ct_tooth->n_vertices() / 10000));
            r = geo::align_icp(*ct_tooth, *fixed, *initial, icp, p);
        }
        if (!r) return r.error();
        LoadOutcome out;
        out.replace_scene = false;
        out.label = "registration";
        const double lm_rms = lm.rms_mm;
        auto result = std::make_shared<geo::IcpResult>(std::move(*r));
        out.apply = [result, lm_rms, fixed_is_crown](AppState& st) {
            st.flow.registration.normal_offset_mm = result->normal_offset_mm;
            auto& reg = st.flow.registration;
            reg.landmark_rms_mm = lm_rms;
            reg.icp_rms_mm = result->rms_mm;
            reg.overlap = result->overlap;
            reg.iterations = result->iterations;
            reg.history = result->history;
            reg.history.push_back(result->moving_to_fixed);
            reg.history_frame = 0;
            reg.frame_counter = 0;
            reg.registered = true;
            st.log.info("registered: landmarks RMS " + mm(lm_rms) + " mm, ICP " +
                        std::to_string(result->iterations) + " iterations, RMS " +
                        mm(result->rms_mm, 4) + " mm, overlap " + mm(100 * result->overlap, 0) +
                        " % (against the " + (fixed_is_crown ? "scan crown" : "whole scan") + ")");
        };
        return out;
    };
}

LoadWork fusion_work(std::shared_ptr<const geo::TriMesh> ct_tooth, Eigen::Isometry3d ct_to_scan,
                     std::shared_ptr<const geo::TriMesh> scan_crown) {
    return [=](const geo::Progress& p) -> geo::Result<LoadOutcome> {
        p.report(0.05, "placing the CT tooth in the scan frame");
        geo::TriMesh moved = *ct_tooth;
        for (auto v : moved.vertices())
            moved.set_point(v, geo::to_point(ct_to_scan * geo::to_eigen(moved.point(v))));
        p.report(0.15, "fusing by Laplacian deformation");
        auto fused = geo::fuse_ct_with_scan(moved, *scan_crown, {}, p);
        if (!fused) return fused.error();
        LoadOutcome out;
        out.report = fused->report;
        const std::string summary =
            "fused: " + std::to_string(fused->constrained) + " crown vertices on the scan (mean " +
            mm(fused->crown_mean_distance_mm, 4) + " mm, max " + mm(fused->crown_max_distance_mm) +
            " mm), " + std::to_string(fused->anchored) + " root vertices kept, " +
            std::to_string(fused->flipped_faces) + " folds";
        out.objects.push_back(
            make_loaded_object(kFusedObject, std::move(fused->mesh), render::kEnamelIvory, false));
        out.replace_scene = false;
        out.replace_same_name = true;
        out.label = "fused tooth";
        out.apply = [summary](AppState& st) {
            st.log.info(summary);
            if (auto* ct = st.find(kCtToothObject)) ct->visible = false;
        };
        return out;
    };
}

LoadWork margin_tracer_work(std::shared_ptr<const geo::TriMesh> mesh, std::string object) {
    return [=](const geo::Progress& p) -> geo::Result<LoadOutcome> {
        p.report(0.1, "curvature and adjacency of " + object);
        auto tracer = geo::MarginTracer::create(*mesh);
        if (!tracer) return tracer.error();
        auto shared = std::make_shared<geo::MarginTracer>(std::move(*tracer));
        LoadOutcome out;
        out.replace_scene = false;
        out.label = "margin tool";
        out.apply = [shared, object](AppState& st) {
            st.flow.margin.tracer = shared;
            st.flow.margin.tracer_object = object;
            st.flow.margin.dirty = true;
            st.log.info("margin tool ready on " + object + ": click along the gingival margin");
        };
        return out;
    };
}

LoadWork cut_work(std::shared_ptr<const geo::TriMesh> mesh, std::string object,
                  std::vector<Eigen::Vector3d> loop) {
    return [=](const geo::Progress& p) -> geo::Result<LoadOutcome> {
        p.report(0.1, "inserting the margin into " + object);
        auto cut = geo::cut_along_polyline(*mesh, loop);
        if (!cut) return cut.error();
        const bool is_scan = object == kScanObject;
        LoadOutcome out;
        out.replace_scene = false;
        out.replace_same_name = true;
        out.label = "cut";
        const std::string crown_name = is_scan ? kScanCrownObject : "clinical crown";
        const std::string rest_name = is_scan ? kGingivaObject : "root";
        const std::size_t crown_faces = cut->crown.n_faces(), rest_faces = cut->rest.n_faces();
        const std::size_t loop_size = cut->cut_loop.size();
        // Crown in a warm enamel tone, the rest in gum pink / dentine: the two parts read apart.
        out.objects.push_back(make_loaded_object(crown_name, std::move(cut->crown),
                                                 glm::vec3(0.96f, 0.86f, 0.62f), false));
        out.objects.push_back(make_loaded_object(
            rest_name, std::move(cut->rest),
            is_scan ? render::kGumPink : glm::vec3(0.80f, 0.66f, 0.52f), is_scan));
        out.apply = [object, crown_name, rest_name, crown_faces, rest_faces,
                     loop_size](AppState& st) {
            if (auto* o = st.find(object)) o->visible = false;
            st.log.info("cut " + object + " along the margin (" + std::to_string(loop_size) +
                        " loop vertices): " + crown_name + " " + std::to_string(crown_faces) +
                        " triangles, " + rest_name + " " + std::to_string(rest_faces));
        };
        return out;
    };
}

LoadWork axis_work(std::shared_ptr<const geo::TriMesh> mesh, std::string object,
                   Eigen::Vector3d origin, int layers) {
    return [=](const geo::Progress& p) -> geo::Result<LoadOutcome> {
        p.report(0.05, "factorising the heat operator");
        const geo::MeshArrays arrays = geo::to_arrays(*mesh);
        auto heat = geo::HeatGeodesics::create(arrays);
        if (!heat) return heat.error();
        if (p.cancelled()) return cancelled();
        p.report(0.6, "geodesic distance from the origin");
        auto distance = heat->distance_from_point(origin);
        if (!distance) return distance.error();
        geo::AxisOptions opt;
        opt.layers = layers;
        auto axis = geo::long_axis_from_geodesics(*heat, arrays, origin, opt);
        if (!axis) return axis.error();
        const double dmax = distance->maxCoeff();
        auto field = std::make_shared<std::vector<float>>(distance->size());
        for (Eigen::Index i = 0; i < distance->size(); ++i)
            (*field)[i] = dmax > 0 ? static_cast<float>((*distance)[i] / dmax) : 0.0f;
        LoadOutcome out;
        out.replace_scene = false;
        out.label = "long axis";
        auto result = std::make_shared<geo::AxisResult>(std::move(*axis));
        out.apply = [=](AppState& st) {
            auto& ax = st.flow.axis;
            ax.object = object;
            ax.origin = origin;
            ax.layers = layers;
            ax.centres = result->layer_centres;
            ax.axis_origin = result->origin;
            ax.axis_direction = result->direction;
            ax.has_axis = true;
            ax.angle_to_truth_deg = -1;
            // The scan crown coincides with a fused tooth's crown and would hide the layers.
            if (object != kScanCrownObject)
                if (auto* crown = st.find(kScanCrownObject)) crown->visible = false;
            if (auto* o = st.find(object)) {
                o->visible = true;
                o->gpu->set_field(*field);
                o->field.style = render::FieldStyle::Bands;
                o->field.bands = layers;
                if (st.flow.truth_axis_direction) {
                    const Eigen::Vector3d d = o->to_world.linear() * result->direction;
                    ax.angle_to_truth_deg =
                        std::acos(std::clamp(d.dot(*st.flow.truth_axis_direction), -1.0, 1.0)) *
                        180.0 / M_PI;
                }
            }
            st.log.info("long axis of " + object + " from " +
                        std::to_string(result->layer_centres.size()) +
                        " geodesic layers (centres RMS " + mm(result->rms_mm) + " mm)" +
                        (ax.angle_to_truth_deg >= 0
                             ? ", " + mm(ax.angle_to_truth_deg, 2) + "° from the truth"
                             : ""));
        };
        return out;
    };
}

std::vector<float> signed_deviation(const geo::TriMesh& mesh, const Eigen::Isometry3d& to_world,
                                    const geo::TriMesh& target, const geo::TriangleBvh& target_bvh,
                                    double max_mm) {
    const geo::MeshArrays t = geo::to_arrays(target);
    std::vector<char> boundary(t.positions.size(), 0);
    for (auto v : target.vertices())
        if (target.is_boundary(v)) boundary[static_cast<std::size_t>(v.idx())] = 1;
    std::vector<float> out(mesh.n_vertices(), render::kFieldNoData);
    for (auto v : mesh.vertices()) {
        const Eigen::Vector3d p = to_world * geo::to_eigen(mesh.point(v));
        auto c = target_bvh.closest_point(p);
        if (!c || c->distance > max_mm || c->triangle >= t.triangles.size()) continue;
        const auto& f = t.triangles[c->triangle];
        // Nearest points on the open rim are not correspondences: the surface simply ends there.
        if (boundary[f[0]] || boundary[f[1]] || boundary[f[2]]) continue;
        const Eigen::Vector3d n =
            (t.positions[f[1]] - t.positions[f[0]]).cross(t.positions[f[2]] - t.positions[f[0]]);
        const double sign = n.dot(p - c->point) >= 0 ? 1.0 : -1.0;
        out[static_cast<std::size_t>(v.idx())] = static_cast<float>(sign * c->distance);
    }
    return out;
}

}  // namespace crownprep::gui

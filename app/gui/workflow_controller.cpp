#include "app/gui/workflow_controller.h"

#include <glm/gtc/type_ptr.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "app/gui/workflow_jobs.h"
#include "geometry/margin/margin_tracer.h"
#include "geometry/margin/propose_margin.h"

namespace crownprep::gui {

namespace {

bool cbct_visible_volume(const AppState& state) {
    return state.flow.cbct.volume && state.flow.cbct.volume_render &&
           (state.flow.tool == Tool::Cbct || state.flow.tool == Tool::Register);
}

glm::vec3 to_glm(const Eigen::Vector3d& p) {
    return {float(p.x()), float(p.y()), float(p.z())};
}

geo::Result<void> refuse(Log& log, const std::string& why) {
    log.warn(why);
    return geo::make_error(geo::ErrorCode::InvalidInput, why);
}

/// Grey-scale window/level: HU level ± window/2 → black..white.
void window_to_rgba(const geo::SliceImage& slice, float window, float level,
                    std::vector<std::uint8_t>& rgba) {
    rgba.resize(slice.hu.size() * 4);
    const float lo = level - 0.5f * window, scale = 255.0f / std::max(window, 1.0f);
    for (std::size_t i = 0; i < slice.hu.size(); ++i) {
        const float g = std::clamp((static_cast<float>(slice.hu[i]) - lo) * scale, 0.0f, 255.0f);
        const auto b = static_cast<std::uint8_t>(g + 0.5f);
        rgba[4 * i + 0] = b;
        rgba[4 * i + 1] = b;
        rgba[4 * i + 2] = b;
        rgba[4 * i + 3] = 255;
    }
}

const char* kToothCandidates[] = {kFusedObject, kCtToothObject, "tooth (truth)"};

}  // namespace

void WorkflowController::on_loaded(AppState& state, const LoadOutcome& outcome) {
    if (!outcome.replace_scene) return;
    const Tool tool = state.flow.tool;
    state.flow = Workflow{};
    state.flow.tool = tool;
    state.flow.truth_ct_to_scan = outcome.truth_ct_to_scan;
    state.flow.truth_axis_direction = outcome.truth_axis_direction;
    scan_voxels_ = {};
    tooth_voxels_ = {};
    deviation_target_ = nullptr;
    auto& cbct = state.flow.cbct;
    cbct.volume = outcome.volume;
    if (cbct.volume) {
        for (int a = 0; a < 3; ++a)
            cbct.slice[a] = cbct.volume->dims[geo::fixed_index_of(geo::SliceAxis(a))] / 2;
    }
    if (outcome.case_data) {
        const app::Case& c = *outcome.case_data;
        cbct.folder = c.inputs.cbct;
        cbct.iso_hu = c.parameters.iso_hu;
        cbct.seed = c.picks.segmentation_seed;
        if (cbct.seed && cbct.volume) {
            // Open the slices through the seed: the tooth is what the clinician came for.
            const Eigen::Vector3d ijk = cbct.volume->patient_to_voxel(*cbct.seed);
            for (int a = 0; a < 3; ++a) {
                const int f = geo::fixed_index_of(geo::SliceAxis(a));
                cbct.slice[a] =
                    std::clamp(static_cast<int>(std::lround(ijk[f])), 0, cbct.volume->dims[f] - 1);
            }
        }
        state.flow.registration.ct_points = c.picks.registration_ct;
        state.flow.registration.scan_points = c.picks.registration_scan;
        state.flow.margin.picks = c.picks.margin;
        state.flow.margin.dirty = true;
        state.flow.axis.origin = c.picks.axis_origin;
        state.flow.axis.layers = c.parameters.axis_layers;
    }
    cbct.revision++;
}

std::vector<Eigen::Vector3d>* WorkflowController::handle_set(AppState& state,
                                                             HandleRef::Set set) const {
    switch (set) {
        case HandleRef::Margin:
            return &state.flow.margin.picks;
        case HandleRef::RegistrationCt:
            return &state.flow.registration.ct_points;
        case HandleRef::RegistrationScan:
            return &state.flow.registration.scan_points;
        case HandleRef::None:
            break;
    }
    return nullptr;
}

Eigen::Vector3d WorkflowController::handle_world(const AppState& state, HandleRef::Set set,
                                                 const Eigen::Vector3d& p) const {
    if (set == HandleRef::RegistrationCt) {
        const ViewObject* ct = state.find(kCtToothObject);
        return (ct ? ct->to_world : state.flow.registration.ct_to_scan) * p;
    }
    if (set == HandleRef::Margin) {
        const ViewObject* o = state.find(state.flow.margin.object);
        return o ? o->to_world * p : p;
    }
    return p;
}

geo::Result<void> WorkflowController::run_action(AppState& state, const std::string& action) {
    auto& flow = state.flow;
    if (state.job.running())
        return refuse(state.log, "busy with '" + state.job.title() + "': wait or cancel it first");
    auto mesh_of = [&](const char* name) -> std::shared_ptr<const geo::TriMesh> {
        const ViewObject* o = state.find(name);
        return o ? o->mesh : nullptr;
    };
    if (action == "segment") {
        if (!flow.cbct.volume)
            return refuse(state.log,
                          "segment: no CBCT is loaded (open a case with a DICOM series)");
        if (!flow.cbct.seed)
            return refuse(state.log,
                          "segment: click on the tooth in a slice pane to place the seed");
        state.job.start("Segmenting the tooth",
                        segmentation_work(flow.cbct.volume, *flow.cbct.seed, flow.cbct.iso_hu));
        return {};
    }
    if (action == "register") {
        auto ct = mesh_of(kCtToothObject);
        if (!ct)
            return refuse(
                state.log,
                "register: no CT tooth yet (segment it in the CBCT tool, or open a case with one)");
        const auto& reg = flow.registration;
        const std::size_t pairs = std::min(reg.ct_points.size(), reg.scan_points.size());
        if (pairs < 3)
            return refuse(
                state.log,
                "register: pick at least 3 corresponding points on the CT tooth and on the scan (" +
                    std::to_string(reg.ct_points.size()) + " and " +
                    std::to_string(reg.scan_points.size()) + " so far)");
        if (reg.ct_points.size() != reg.scan_points.size())
            return refuse(state.log, "register: " + std::to_string(reg.ct_points.size()) +
                                         " CT points but " +
                                         std::to_string(reg.scan_points.size()) +
                                         " scan points: every point needs its partner");
        auto crown = mesh_of(kScanCrownObject);
        auto fixed = crown ? crown : mesh_of(kScanObject);
        if (!fixed) return refuse(state.log, "register: no scan is loaded");
        state.job.start(
            "Registering CT to scan",
            registration_work(ct, fixed, crown != nullptr, reg.ct_points, reg.scan_points));
        return {};
    }
    if (action == "fuse") {
        auto ct = mesh_of(kCtToothObject);
        auto crown = mesh_of(kScanCrownObject);
        if (!ct || !flow.registration.registered)
            return refuse(state.log, "fuse: register the CT tooth to the scan first");
        if (!crown)
            return refuse(state.log,
                          "fuse: cut the scan crown along the margin first (Margin tool)");
        state.job.start("Fusing CT and scan", fusion_work(ct, flow.registration.ct_to_scan, crown));
        return {};
    }
    if (action == "margin-tool") {
        auto m = mesh_of(flow.margin.object.c_str());
        if (!m) return refuse(state.log, "margin: no mesh named '" + flow.margin.object + "'");
        if (flow.margin.tracer && flow.margin.tracer_object == flow.margin.object) return {};
        state.job.start("Preparing the margin tool", margin_tracer_work(m, flow.margin.object));
        return {};
    }
    if (action == "propose-margin") {
        auto& mg = flow.margin;
        if (!mg.tracer || mg.tracer_object != mg.object)
            return refuse(state.log, "margin: the margin tool is not ready yet");
        const ViewObject* o = state.find(mg.object);
        Eigen::Vector3d hint = flow.axis.origin.value_or(Eigen::Vector3d::Zero());
        if (!flow.axis.origin && o) hint = o->bounds.center();
        auto picks = geo::propose_margin(*mg.tracer, geo::to_arrays(*o->mesh), hint);
        if (!picks) return refuse(state.log, "margin proposal: " + picks.error().message);
        mg.picks = *picks;
        mg.dirty = true;
        state.log.info("proposed a margin from curvature (" + std::to_string(picks->size()) +
                       " picks): check and edit it");
        return {};
    }
    if (action == "cut") {
        auto m = mesh_of(flow.margin.object.c_str());
        if (!m || flow.margin.loop.size() < 3)
            return refuse(state.log, "cut: trace a closed margin first (3 picks or more)");
        state.job.start("Cutting along the margin",
                        cut_work(m, flow.margin.object, flow.margin.loop));
        return {};
    }
    if (action == "axis") {
        const ViewObject* tooth = nullptr;
        for (const char* name : kToothCandidates)
            if ((tooth = state.find(name))) break;
        if (!flow.axis.object.empty())
            if (const ViewObject* chosen = state.find(flow.axis.object)) tooth = chosen;
        if (!tooth) return refuse(state.log, "axis: no tooth mesh (segment or fuse one first)");
        if (!flow.axis.origin)
            return refuse(state.log, "axis: click the origin on the crown (central fossa)");
        // The origin is kept in the scene frame; the job works in the tooth's own frame.
        const Eigen::Vector3d local = tooth->to_world.inverse() * *flow.axis.origin;
        state.job.start("Long axis from geodesics",
                        axis_work(tooth->mesh, tooth->name, local, flow.axis.layers));
        return {};
    }
    if (action == "deviation") {
        refresh_deviation(state);
        return {};
    }
    if (action == "clear-margin") {
        flow.margin.picks.clear();
        flow.margin.loop.clear();
        flow.margin.preview.clear();
        flow.margin.error.clear();
        return {};
    }
    if (action == "clear-registration") {
        flow.registration.ct_points.clear();
        flow.registration.scan_points.clear();
        return {};
    }
    return refuse(state.log, "unknown action '" + action + "'");
}

std::size_t WorkflowController::margin_insert_index(const MarginState& margin,
                                                    const Eigen::Vector3d& p) const {
    const auto& picks = margin.picks;
    if (picks.size() < 3) return picks.size();
    std::size_t best = picks.size();
    double best_cost = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < picks.size(); ++i) {
        const auto& a = picks[i];
        const auto& b = picks[(i + 1) % picks.size()];
        const double cost = (a - p).norm() + (p - b).norm() - (a - b).norm();
        if (cost < best_cost) {
            best_cost = cost;
            best = i + 1;
        }
    }
    return best;
}

void WorkflowController::update_preview(AppState& state, const Eigen::Vector3d& p) {
    auto& mg = state.flow.margin;
    if (!mg.tracer || mg.picks.empty()) {
        mg.preview.clear();
        return;
    }
    auto v = mg.tracer->nearest_vertex(p);
    if (!v) {
        mg.preview.clear();
        return;
    }
    if (*v == preview_vertex_) return;
    preview_vertex_ = *v;
    const std::size_t at = margin_insert_index(mg, p);
    const Eigen::Vector3d& before = mg.picks[(at + mg.picks.size() - 1) % mg.picks.size()];
    mg.preview.clear();
    if (auto a = mg.tracer->path(before, p)) mg.preview = *a;
    if (mg.picks.size() >= 3) {
        const Eigen::Vector3d& after = mg.picks[at % mg.picks.size()];
        if (auto b = mg.tracer->path(p, after))
            mg.preview.insert(mg.preview.end(), b->begin(), b->end());
    }
}

bool WorkflowController::on_hover(AppState& state, const std::optional<Pick>& pick, bool left_down,
                                  bool left_pressed, const glm::dvec2& cursor,
                                  const std::function<glm::dvec2(const glm::dvec3&)>& screen_of) {
    auto& flow = state.flow;
    // Dragging: the handle follows the surface under the cursor (its own mesh only).
    if (flow.dragging.valid()) {
        if (!left_down) {
            flow.dragging = {};
            return false;
        }
        auto* set = handle_set(state, flow.dragging.set);
        if (pick && set && flow.dragging.index < static_cast<int>(set->size())) {
            const bool margin = flow.dragging.set == HandleRef::Margin;
            const bool ct = flow.dragging.set == HandleRef::RegistrationCt;
            const bool ok = margin ? pick->object == flow.margin.object
                            : ct   ? pick->object == kCtToothObject
                                   : pick->object != kCtToothObject;
            if (ok) {
                (*set)[flow.dragging.index] =
                    Eigen::Vector3d(pick->local.x, pick->local.y, pick->local.z);
                if (margin) flow.margin.dirty = true;
            }
        }
        return true;
    }
    // Hover: the nearest handle of the active tool within 12 px.
    flow.hovered = {};
    std::vector<HandleRef::Set> sets;
    if (flow.tool == Tool::Margin) sets = {HandleRef::Margin};
    if (flow.tool == Tool::Register)
        sets = {HandleRef::RegistrationCt, HandleRef::RegistrationScan};
    double best = 12.0;
    for (HandleRef::Set s : sets) {
        const auto* points = handle_set(state, s);
        for (std::size_t i = 0; i < points->size(); ++i) {
            const Eigen::Vector3d w = handle_world(state, s, (*points)[i]);
            const double d = glm::distance(screen_of(glm::dvec3(w.x(), w.y(), w.z())), cursor);
            if (d < best) {
                best = d;
                flow.hovered = {s, static_cast<int>(i)};
            }
        }
    }
    if (left_pressed && flow.hovered.valid()) {
        flow.dragging = flow.hovered;
        return true;
    }
    if (flow.tool == Tool::Margin && flow.margin.live_preview && !flow.hovered.valid() && pick &&
        pick->object == flow.margin.object)
        update_preview(state, Eigen::Vector3d(pick->local.x, pick->local.y, pick->local.z));
    else if (flow.tool != Tool::Margin || !pick) {
        flow.margin.preview.clear();
        preview_vertex_ = -1;
    }
    return false;
}

bool WorkflowController::on_click(AppState& state, const std::optional<Pick>& pick, int button) {
    auto& flow = state.flow;
    if (button == 1) {  // right click: delete the handle under the cursor
        if (!flow.hovered.valid()) return false;
        auto* set = handle_set(state, flow.hovered.set);
        if (set && flow.hovered.index < static_cast<int>(set->size())) {
            set->erase(set->begin() + flow.hovered.index);
            if (flow.hovered.set == HandleRef::Margin) flow.margin.dirty = true;
            state.log.info("deleted point " + std::to_string(flow.hovered.index + 1));
        }
        flow.hovered = {};
        return true;
    }
    if (button != 0 || !pick || flow.hovered.valid()) return flow.hovered.valid();
    const Eigen::Vector3d local(pick->local.x, pick->local.y, pick->local.z);
    const Eigen::Vector3d world(pick->point.x, pick->point.y, pick->point.z);
    switch (flow.tool) {
        case Tool::Register:
            if (pick->object == kCtToothObject)
                flow.registration.ct_points.push_back(local);
            else
                flow.registration.scan_points.push_back(world);
            return true;
        case Tool::Margin: {
            if (pick->object != flow.margin.object) {
                state.log.info("margin points go on the " + flow.margin.object + " (this is " +
                               pick->object + ")");
                return true;
            }
            auto& picks = flow.margin.picks;
            picks.insert(picks.begin() +
                             static_cast<std::ptrdiff_t>(margin_insert_index(flow.margin, local)),
                         local);
            flow.margin.dirty = true;
            preview_vertex_ = -1;
            return true;
        }
        case Tool::Axis:
            flow.axis.origin = world;
            flow.axis.object = pick->object;
            (void)run_action(state, "axis");
            return true;
        case Tool::View:
        case Tool::Cbct:
            return false;
    }
    return false;
}

void WorkflowController::on_slice_click(AppState& state, geo::SliceAxis axis, double u, double v) {
    auto& cbct = state.flow.cbct;
    if (!cbct.volume) return;
    const int a = static_cast<int>(axis);
    const auto [iu, iv] = geo::image_indices_of(axis);
    Eigen::Vector3d ijk;
    ijk[geo::fixed_index_of(axis)] = cbct.slice[a];
    ijk[iu] = u;
    ijk[iv] = v;
    for (int other = 0; other < 3; ++other) {
        if (other == a) continue;
        const int f = geo::fixed_index_of(geo::SliceAxis(other));
        cbct.slice[other] =
            std::clamp(static_cast<int>(std::lround(ijk[f])), 0, cbct.volume->dims[f] - 1);
    }
    cbct.seed = cbct.volume->voxel_to_patient(ijk);
    cbct.revision++;
    const auto hu = cbct.volume->sample_hu(*cbct.seed);
    char buf[160];
    std::snprintf(buf, sizeof buf, "seed at (%.2f, %.2f, %.2f) mm, %.0f HU%s", cbct.seed->x(),
                  cbct.seed->y(), cbct.seed->z(), hu,
                  hu < cbct.iso_hu
                      ? " (below the tooth threshold: it will snap to the nearest tooth voxel)"
                      : "");
    state.log.info(buf);
}

void WorkflowController::retrace_margin(AppState& state) {
    auto& mg = state.flow.margin;
    if (!mg.dirty) return;
    if (!mg.tracer || mg.tracer_object != mg.object) return;
    mg.dirty = false;
    if (mg.picks.size() < 3) {
        mg.loop.clear();
        mg.error = mg.picks.empty() ? ""
                                    : "add " + std::to_string(3 - mg.picks.size()) +
                                          " more point(s) to close the margin";
        return;
    }
    const auto t0 = std::chrono::steady_clock::now();
    auto line = mg.tracer->trace_closed(mg.picks);
    mg.last_update_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (!line) {
        mg.error = line.error().message;
        return;
    }
    mg.error.clear();
    mg.loop = line->points;
    mg.length_mm = line->length_mm;
}

void WorkflowController::refresh_deviation(AppState& state) {
    auto& reg = state.flow.registration;
    ViewObject* ct = state.find(kCtToothObject);
    const ViewObject* crown = state.find(kScanCrownObject);
    const ViewObject* target = crown ? crown : state.find(kScanObject);
    if (!reg.show_deviation || !reg.registered || !target || !target->bvh) {
        for (auto& o : state.objects)
            o.field.style = o.field.style == render::FieldStyle::Deviation
                                ? render::FieldStyle::None
                                : o.field.style;
        return;
    }
    for (ViewObject* o : {ct, state.find(kFusedObject)}) {
        if (!o || !o->mesh) continue;
        std::vector<float> d =
            signed_deviation(*o->mesh, o->to_world, *target->mesh, *target->bvh, 1.0);
        double sum = 0, mx = 0;
        std::size_t n = 0;
        for (float v : d)
            if (v < render::kFieldNoData) {
                sum += std::abs(v);
                mx = std::max(mx, static_cast<double>(std::abs(v)));
                ++n;
            }
        o->gpu->set_field(std::move(d));
        o->field.style = render::FieldStyle::Deviation;
        o->field.range_mm = reg.deviation_range_mm;
        o->field.tolerance_mm = reg.deviation_tolerance_mm;
        reg.deviation_object = o->name;
        reg.deviation_mean_mm = n ? sum / static_cast<double>(n) : 0.0;
        reg.deviation_max_mm = mx;
        reg.deviation_vertices = n;
    }
}

void WorkflowController::refresh_slices(AppState& state) {
    auto& cbct = state.flow.cbct;
    if (!cbct.volume || cbct.drawn_revision == cbct.revision) return;
    cbct.drawn_revision = cbct.revision;
    const geo::VoxelGrid grid = cbct.volume->grid();
    const Eigen::Isometry3d scan_to_ct = state.flow.registration.ct_to_scan.inverse();
    auto prepare = [&](VoxelMesh& cache, const ViewObject* o, const Eigen::Isometry3d& to_patient) {
        if (!o || !o->mesh) {
            cache = {};
            return;
        }
        if (cache.mesh == o->mesh.get() && cache.transform.isApprox(to_patient.matrix(), 1e-12))
            return;
        const geo::MeshArrays arrays = geo::to_arrays(*o->mesh);
        cache.mesh = o->mesh.get();
        cache.transform = to_patient.matrix();
        cache.voxels = geo::to_voxel_coordinates(arrays, to_patient, grid);
        cache.triangles = arrays.triangles;
    };
    const ViewObject* scan = state.find(kScanObject);
    if (cbct.overlay_scan && state.flow.registration.registered)
        prepare(scan_voxels_, scan,
                scan_to_ct * (scan ? scan->to_world : Eigen::Isometry3d::Identity()));
    else
        scan_voxels_ = {};
    const ViewObject* tooth = state.find(kFusedObject);
    if (!tooth) tooth = state.find(kCtToothObject);
    if (cbct.overlay_tooth && tooth)
        prepare(tooth_voxels_, tooth, scan_to_ct * tooth->to_world);
    else
        tooth_voxels_ = {};

    std::vector<std::uint8_t> rgba;
    for (int a = 0; a < 3; ++a) {
        const auto axis = geo::SliceAxis(a);
        const geo::SliceImage slice = geo::extract_slice(*cbct.volume, axis, cbct.slice[a]);
        window_to_rgba(slice, cbct.window, cbct.level, rgba);
        textures_[a].upload(rgba, slice.width, slice.height);
        cbct.textures[a] = textures_[a].id();
        cbct.image_w[a] = slice.width;
        cbct.image_h[a] = slice.height;
        cbct.pixel_mm_u[a] = static_cast<float>(slice.pixel_mm_u);
        cbct.pixel_mm_v[a] = static_cast<float>(slice.pixel_mm_v);
        cbct.scan_contour[a] = scan_voxels_.mesh
                                   ? geo::slice_contour(scan_voxels_.voxels, scan_voxels_.triangles,
                                                        axis, cbct.slice[a])
                                   : std::vector<Eigen::Vector2f>{};
        cbct.tooth_contour[a] =
            tooth_voxels_.mesh ? geo::slice_contour(tooth_voxels_.voxels, tooth_voxels_.triangles,
                                                    axis, cbct.slice[a])
                               : std::vector<Eigen::Vector2f>{};
    }
}

void WorkflowController::upload_volume(AppState& state) {
    const auto& cbct = state.flow.cbct;
    if (!cbct.volume || !cbct.volume_render || volume_uploaded_ == cbct.volume.get()) return;
    const geo::Volume& v = *cbct.volume;
    // At most 256 samples along any axis: a chairside GPU (or llvmpipe) keeps its frame rate and
    // the 3-D overview needs no more; the slices keep full resolution.
    const int longest = std::max({v.dims[0], v.dims[1], v.dims[2]});
    volume_stride_ = std::max(1, (longest + 255) / 256);
    const int s = volume_stride_;
    const glm::ivec3 n((v.dims[0] + s - 1) / s, (v.dims[1] + s - 1) / s, (v.dims[2] + s - 1) / s);
    std::vector<std::uint16_t> samples(static_cast<std::size_t>(n.x) * n.y * n.z);
    std::size_t at = 0;
    for (int k = 0; k < n.z; ++k)
        for (int j = 0; j < n.y; ++j)
            for (int i = 0; i < n.x; ++i)
                samples[at++] =
                    static_cast<std::uint16_t>(static_cast<int>(v.at(i * s, j * s, k * s)) + 32768);
    volume_texture_.upload(samples, n.x, n.y, n.z);
    volume_texture_dims_ = n;
    volume_uploaded_ = cbct.volume.get();
    if (s > 1)
        state.log.info("volume rendering at every " + std::to_string(s) + "th voxel (" +
                       std::to_string(n.x) + "x" + std::to_string(n.y) + "x" + std::to_string(n.z) +
                       ")");
}

void WorkflowController::update(AppState& state) {
    upload_volume(state);
    auto& reg = state.flow.registration;
    if (reg.history_frame >= 0 && !reg.history.empty()) {
        if (++reg.frame_counter >= reg.frames_per_step) {
            reg.frame_counter = 0;
            reg.ct_to_scan =
                reg.history[std::min<std::size_t>(reg.history_frame, reg.history.size() - 1)];
            if (++reg.history_frame >= static_cast<int>(reg.history.size())) {
                reg.history_frame = -1;
                reg.ct_to_scan = reg.history.back();
                deviation_target_ = nullptr;
                refresh_deviation(state);
                // The map lies on the CT tooth where it meets the scan: ghost the scan so the
                // colours are not hidden under a coincident opaque surface.
                if (reg.show_deviation)
                    for (const char* name : {kScanCrownObject, kScanObject})
                        if (auto* o = state.find(name);
                            o && o->visible && o->material.opacity > 0.35f) {
                            o->material.opacity = 0.3f;
                            state.log.info(
                                std::string(name) +
                                " shown as a ghost (opacity 0.3) over the deviation map");
                        }
            }
            if (auto* ct = state.find(kCtToothObject)) ct->to_world = reg.ct_to_scan;
            state.flow.cbct.revision++;
        }
    }
    // New objects (a fused tooth, a new cut) get their deviation map once.
    const ViewObject* fused = state.find(kFusedObject);
    if (fused && fused->mesh.get() != deviation_target_ && reg.history_frame < 0) {
        deviation_target_ = fused->mesh.get();
        refresh_deviation(state);
        state.flow.cbct.revision++;
    }
    if (auto click = state.flow.cbct.pending_click) {
        state.flow.cbct.pending_click.reset();
        on_slice_click(state, geo::SliceAxis(click->axis), click->u, click->v);
    }
    retrace_margin(state);
    refresh_slices(state);
}

void WorkflowController::add_to_scene(const AppState& state, render::RenderScene& scene,
                                      float r) const {
    const auto& flow = state.flow;
    auto handle_color = [&](HandleRef::Set set, int i, const glm::vec3& base) {
        const HandleRef h{set, i};
        return flow.dragging == h || flow.hovered == h ? glm::vec3(1.0f, 1.0f, 1.0f) : base;
    };
    // Margin: picks, loop, live preview.
    const ViewObject* margin_obj = state.find(flow.margin.object);
    const Eigen::Isometry3d margin_to_world =
        margin_obj ? margin_obj->to_world : Eigen::Isometry3d::Identity();
    const bool margin_tool = flow.tool == Tool::Margin;
    if (margin_tool || !flow.margin.loop.empty()) {
        if (margin_tool)
            for (std::size_t i = 0; i < flow.margin.picks.size(); ++i)
                scene.markers.push_back(
                    {to_glm(margin_to_world * flow.margin.picks[i]), 0.8f * r,
                     handle_color(HandleRef::Margin, int(i), glm::vec3(0.98f, 0.55f, 0.15f)),
                     true});
        if (flow.margin.loop.size() >= 2) {
            render::Polyline line;
            for (const auto& p : flow.margin.loop)
                line.points.push_back(to_glm(margin_to_world * p));
            line.closed = true;
            line.color = flow.margin.error.empty() ? glm::vec4(1.0f, 0.80f, 0.20f, 1.0f)
                                                   : glm::vec4(1.0f, 0.4f, 0.3f, 1.0f);
            line.width_px = 3.0f;
            line.show_hidden = true;
            scene.polylines.push_back(std::move(line));
        }
        if (margin_tool && flow.margin.preview.size() >= 2) {
            render::Polyline line;
            for (const auto& p : flow.margin.preview)
                line.points.push_back(to_glm(margin_to_world * p));
            line.color = {0.55f, 0.95f, 1.0f, 0.9f};
            line.width_px = 2.0f;
            line.show_hidden = true;
            scene.polylines.push_back(std::move(line));
        }
    }
    // Registration picks: CT blue, scan orange (numbers are drawn by the overlay panel).
    if (flow.tool == Tool::Register) {
        const auto& reg = flow.registration;
        for (std::size_t i = 0; i < reg.ct_points.size(); ++i)
            scene.markers.push_back(
                {to_glm(handle_world(state, HandleRef::RegistrationCt, reg.ct_points[i])), 0.8f * r,
                 handle_color(HandleRef::RegistrationCt, int(i), glm::vec3(0.20f, 0.55f, 1.0f)),
                 false});
        for (std::size_t i = 0; i < reg.scan_points.size(); ++i)
            scene.markers.push_back(
                {to_glm(reg.scan_points[i]), 0.8f * r,
                 handle_color(HandleRef::RegistrationScan, int(i), glm::vec3(1.0f, 0.55f, 0.15f)),
                 false});
    }
    // Axis: origin, layer centres, the fitted line through them.
    if (flow.axis.has_axis) {
        const ViewObject* tooth = state.find(flow.axis.object);
        const Eigen::Isometry3d T = tooth ? tooth->to_world : Eigen::Isometry3d::Identity();
        for (const auto& c : flow.axis.centres)
            scene.markers.push_back(
                {to_glm(T * c), 0.55f * r, glm::vec3(0.95f, 0.3f, 0.55f), true});
        render::Polyline axis;
        const Eigen::Vector3d o = T * flow.axis.axis_origin,
                              d = T.linear() * flow.axis.axis_direction;
        double half = 8.0;
        if (tooth) half = 0.6 * tooth->bounds.size().norm();
        axis.points = {to_glm(o - half * d), to_glm(o + half * d)};
        axis.color = {0.95f, 0.3f, 0.55f, 1.0f};
        axis.width_px = 3.0f;
        axis.show_hidden = true;
        scene.polylines.push_back(std::move(axis));
    }
    if (flow.axis.origin && (flow.tool == Tool::Axis || flow.axis.has_axis))
        scene.markers.push_back(
            {to_glm(*flow.axis.origin), 0.8f * r, glm::vec3(0.95f, 0.3f, 0.55f), true});
    // CBCT volume rendering, placed through the registration.
    if (cbct_visible_volume(state) && volume_texture_.id()) {
        const geo::Volume& v = *flow.cbct.volume;
        const double s = volume_stride_;
        // Texture coordinate t ↔ sampled voxel t·n - ½ ↔ voxel s·(t·n - ½).
        Eigen::Matrix4d tex_to_voxel = Eigen::Matrix4d::Identity();
        for (int a = 0; a < 3; ++a) {
            tex_to_voxel(a, a) = s * volume_texture_dims_[a];
            tex_to_voxel(a, 3) = -0.5 * s;
        }
        const Eigen::Matrix4d m = flow.registration.ct_to_scan.matrix() *
                                  v.grid().voxel_to_patient_matrix() * tex_to_voxel;
        render::VolumeView view;
        view.texture = volume_texture_.id();
        view.texture_to_world = glm::mat4(glm::make_mat4(Eigen::Matrix4f(m.cast<float>()).data()));
        view.dims = volume_texture_dims_;
        view.preset = static_cast<render::VolumePreset>(flow.cbct.volume_preset);
        view.opacity = flow.cbct.volume_opacity;
        scene.volume = view;
    }
    // CBCT: the three slice planes, placed through the registration.
    const auto& cbct = flow.cbct;
    if (cbct.volume && cbct.planes_in_3d &&
        (flow.tool == Tool::Cbct || flow.tool == Tool::Register)) {
        const geo::VoxelGrid grid = cbct.volume->grid();
        const glm::vec4 frame_colors[3] = {
            {0.35f, 0.85f, 0.55f, 1}, {0.35f, 0.65f, 1.0f, 1}, {1.0f, 0.7f, 0.3f, 1}};
        for (int a = 0; a < 3; ++a) {
            if (!cbct.textures[a]) continue;
            render::ImagePlane plane;
            const auto corners = geo::slice_corners(grid, geo::SliceAxis(a), cbct.slice[a]);
            for (int c = 0; c < 4; ++c)
                plane.corners[c] = to_glm(flow.registration.ct_to_scan * corners[c]);
            plane.texture = cbct.textures[a];
            plane.opacity = 0.85f;
            plane.frame_color = frame_colors[a];
            scene.planes.push_back(plane);
        }
        if (cbct.seed)
            scene.markers.push_back({to_glm(flow.registration.ct_to_scan * *cbct.seed), 0.8f * r,
                                     glm::vec3(0.3f, 1.0f, 0.5f), true});
    }
}

}  // namespace crownprep::gui

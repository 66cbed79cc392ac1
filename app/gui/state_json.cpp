#include "app/gui/state_json.h"

#include <nlohmann/json.hpp>

namespace crownprep::gui {

namespace {
nlohmann::json vec(const glm::dvec3& v) { return {v.x, v.y, v.z}; }
nlohmann::json vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
nlohmann::json pick_json(const Pick& p) {
    return {{"point_mm", vec(p.point)}, {"object", p.object}, {"triangle", p.triangle},
            {"pixel", {p.pixel.x, p.pixel.y}}, {"distance_mm", p.distance_mm}};
}
}  // namespace

std::string state_to_json(const AppState& state, const glm::ivec2& window_size,
                          const glm::ivec2& framebuffer_size) {
    nlohmann::json j;
    j["loaded"] = state.loaded_label;
    j["case"] = state.case_file.string();
    j["objects"] = nlohmann::json::array();
    for (const auto& o : state.objects) {
        j["objects"].push_back({{"name", o.name},
                                {"source", o.source.string()},
                                {"triangles", o.num_triangles},
                                {"vertices", o.num_vertices},
                                {"visible", o.visible},
                                {"opacity", o.material.opacity},
                                {"color", {o.material.color.r, o.material.color.g, o.material.color.b}},
                                {"bounds_min_mm", vec(o.bounds.min)},
                                {"bounds_max_mm", vec(o.bounds.max)}});
    }
    j["pick"] = state.last_pick ? pick_json(*state.last_pick) : nlohmann::json(nullptr);
    j["picks"] = nlohmann::json::array();
    for (const auto& p : state.picks) j["picks"].push_back(pick_json(p));
    const auto& c = state.camera;
    j["camera"] = {{"eye_mm", vec(glm::dvec3(c.eye()))},
                   {"target_mm", vec(glm::dvec3(c.target()))},
                   {"up", vec(glm::dvec3(c.up()))},
                   {"fov_y_deg", glm::degrees(c.fov_y())},
                   {"distance_mm", c.distance()}};
    j["window"] = {{"width", window_size.x}, {"height", window_size.y},
                   {"framebuffer_width", framebuffer_size.x}, {"framebuffer_height", framebuffer_size.y}};
    j["clip"] = {{"enabled", state.clip.enabled}, {"axis", state.clip.axis},
                 {"position", state.clip.position}, {"flip", state.clip.flip}};
    j["errors"] = nlohmann::json::array();
    j["warnings"] = nlohmann::json::array();
    for (const auto& e : state.log.entries()) {
        if (e.level == LogLevel::Error) j["errors"].push_back(e.text);
        if (e.level == LogLevel::Warning) j["warnings"].push_back(e.text);
    }
    j["loading"] = state.job.running();
    const auto& f = state.flow;
    j["tool"] = to_string(f.tool);
    nlohmann::json cbct = nullptr;
    if (f.cbct.volume) {
        cbct = {{"dims", {f.cbct.volume->dims[0], f.cbct.volume->dims[1], f.cbct.volume->dims[2]}},
                {"slice", {f.cbct.slice[0], f.cbct.slice[1], f.cbct.slice[2]}},
                {"window", f.cbct.window}, {"level", f.cbct.level},
                {"seed_mm", f.cbct.seed ? vec(*f.cbct.seed) : nlohmann::json(nullptr)},
                {"contour_segments", {{"scan", {f.cbct.scan_contour[0].size() / 2, f.cbct.scan_contour[1].size() / 2,
                                               f.cbct.scan_contour[2].size() / 2}},
                                      {"tooth", {f.cbct.tooth_contour[0].size() / 2, f.cbct.tooth_contour[1].size() / 2,
                                                f.cbct.tooth_contour[2].size() / 2}}}}};
    }
    j["cbct"] = cbct;
    const auto& r = f.registration;
    nlohmann::json reg = {{"ct_points", r.ct_points.size()}, {"scan_points", r.scan_points.size()},
                          {"registered", r.registered}, {"animating", r.history_frame >= 0},
                          {"iterations", r.iterations}, {"icp_rms_mm", r.icp_rms_mm},
                          {"landmark_rms_mm", r.landmark_rms_mm}, {"overlap", r.overlap},
                          {"deviation_object", r.deviation_object}, {"deviation_mean_mm", r.deviation_mean_mm},
                          {"deviation_max_mm", r.deviation_max_mm}, {"deviation_vertices", r.deviation_vertices}};
    Eigen::Matrix4d t = r.ct_to_scan.matrix();
    reg["ct_to_scan"] = {{t(0, 0), t(0, 1), t(0, 2), t(0, 3)}, {t(1, 0), t(1, 1), t(1, 2), t(1, 3)},
                         {t(2, 0), t(2, 1), t(2, 2), t(2, 3)}, {t(3, 0), t(3, 1), t(3, 2), t(3, 3)}};
    j["registration"] = reg;
    nlohmann::json picks = nlohmann::json::array();
    for (const auto& p : f.margin.picks) picks.push_back(vec(p));
    nlohmann::json loop = nlohmann::json::array();
    for (const auto& p : f.margin.loop) loop.push_back(vec(p));
    // Where each margin pick is on screen (window pixels), so scripts can grab and drag it.
    nlohmann::json picks_px = nlohmann::json::array();
    {
        const float aspect = static_cast<float>(framebuffer_size.x) / static_cast<float>(std::max(framebuffer_size.y, 1));
        const glm::mat4 vp = state.camera.projection_matrix(aspect) * state.camera.view_matrix();
        const ViewObject* o = state.find(f.margin.object);
        for (const auto& p : f.margin.picks) {
            const Eigen::Vector3d w = o ? o->to_world * p : p;
            const glm::vec4 clip = vp * glm::vec4(float(w.x()), float(w.y()), float(w.z()), 1.0f);
            picks_px.push_back({(0.5 * clip.x / clip.w + 0.5) * window_size.x, (0.5 - 0.5 * clip.y / clip.w) * window_size.y});
        }
    }
    j["margin"] = {{"object", f.margin.object}, {"picks_px", picks_px}, {"ready", f.margin.tracer != nullptr},
                   {"picks", picks}, {"loop", loop}, {"length_mm", f.margin.length_mm},
                   {"update_ms", f.margin.last_update_ms}, {"error", f.margin.error},
                   {"preview_points", f.margin.preview.size()}};
    j["axis"] = {{"object", f.axis.object}, {"has_axis", f.axis.has_axis}, {"layers", f.axis.layers},
                 {"centres", f.axis.centres.size()}, {"direction", vec(f.axis.axis_direction)},
                 {"angle_to_truth_deg", f.axis.angle_to_truth_deg}};
    return j.dump(2) + "\n";
}

}  // namespace crownprep::gui

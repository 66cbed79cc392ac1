#include "app/gui/state_json.h"

#include <nlohmann/json.hpp>

#include "app/case/stages.h"
#include "app/gui/plan_view.h"
#include "app/gui/tools/tool.h"

namespace crownprep::gui {

namespace {
nlohmann::json vec(const glm::dvec3& v) { return {v.x, v.y, v.z}; }
nlohmann::json pick_json(const Pick& p) {
    return {{"point_mm", vec(p.point)}, {"object", p.object}, {"triangle", p.triangle},
            {"pixel", {p.pixel.x, p.pixel.y}}, {"distance_mm", p.distance_mm}};
}
}  // namespace

std::string state_to_json(const AppState& state, const ToolSet& tools, const ToolContext& ctx,
                          const glm::ivec2& window_size, const glm::ivec2& framebuffer_size) {
    nlohmann::json j;
    j["loaded"] = state.loaded_label;
    j["case"] = state.case_file.string();
    j["modified"] = state.modified();
    j["undo_steps"] = state.history.undo_steps();
    j["undo_label"] = state.history.undo_label();
    j["redo_label"] = state.history.redo_label();
    j["objects"] = nlohmann::json::array();
    for (const auto& o : state.objects) {
        j["objects"].push_back({{"name", o.name},
                                {"source", o.source.string()},
                                {"triangles", o.num_triangles},
                                {"vertices", o.num_vertices},
                                {"visible", o.visible},
                                {"opacity", o.material.opacity},
                                {"color", {o.material.color.r, o.material.color.g, o.material.color.b}},
                                {"bounds_min_mm", {o.bounds.min.x(), o.bounds.min.y(), o.bounds.min.z()}},
                                {"bounds_max_mm", {o.bounds.max.x(), o.bounds.max.y(), o.bounds.max.z()}},
                                {"revision", o.revision},
                                {"field", static_cast<int>(o.field.style)}});
    }
    j["pick"] = state.last_pick ? pick_json(*state.last_pick) : nlohmann::json(nullptr);
    j["picks"] = nlohmann::json::array();
    for (const auto& p : state.picks) j["picks"].push_back(pick_json(p));
    const auto& c = state.camera;
    j["camera"] = {{"eye_mm", vec(glm::dvec3(c.eye()))},
                   {"target_mm", vec(glm::dvec3(c.target()))},
                   {"up", vec(glm::dvec3(c.up()))},
                   {"frame_up", vec(glm::dvec3(c.frame_up()))},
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
    j["loading"] = state.load.running();
    j["tool"] = state.active_tool;
    nlohmann::json stages = nlohmann::json::object();
    for (app::StageId s : app::all_stages())
        stages[app::stage_key(s)] = {{"status", stage_status(state, s)},
                                     {"revision", state.plan.slot(s).revision},
                                     {"error", state.stage_error[app::index(s)]},
                                     {"figures", state.plan.has(s) ? app::stage_def(s).figures(state.plan)
                                                                   : nlohmann::json(nullptr)}};
    j["stages"] = stages;
    const Eigen::Vector3d up = state.plan.occlusal();
    j["occlusal"] = {up.x(), up.y(), up.z()};
    j["parameters"] = nlohmann::json::parse(app::case_to_json(state.plan.doc(), {}))["parameters"];
    // Each tool's own state under its key; the older keys the tests read stay as they were.
    for (const auto& t : tools.tools()) {
        const nlohmann::json ts = t->state_json(ctx);
        const std::string key = t->key();
        j[key == "register" ? "registration" : key] = ts;
    }
    return j.dump(2) + "\n";
}

}  // namespace crownprep::gui

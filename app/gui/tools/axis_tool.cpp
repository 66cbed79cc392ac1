// The Axis tool (stage 7): click the geodesic origin on the crown; the geodesic distance is shown
// in layers, with their centres and the fitted long axis.

#include <imgui.h>

#include <algorithm>
#include <cmath>

#include "app/gui/tools/tool.h"
#include "app/gui/tools/tool_ui.h"

namespace crownprep::gui {

namespace {

using app::ScanPoint;
using app::StageId;

class AxisTool final : public Tool {
  public:
    const char* key() const override { return "axis"; }
    const char* label() const override { return "Axis"; }
    const char* help() const override {
        return "Click the origin on the crown (the central fossa; any point on the occlusal half "
               "gives the same axis).";
    }
    std::vector<ToolAction> actions() const override {
        return {{"axis", 0, 0, "", "compute the long axis from geodesic layers"}};
    }

    geo::Result<void> run_action(ToolContext& ctx, const std::string& name,
                                 const std::vector<std::string>& args) override {
        if (name == "axis") return ctx.run_stage(StageId::Axis, "Long axis from geodesics");
        return Tool::run_action(ctx, name, args);
    }

    void activate(ToolContext& ctx) override {
        // The layers lie on the fused tooth; the scan crown coincides with its crown and hides them.
        if (ViewObject* f = ctx.state().find(kFusedObject)) {
            f->visible = true;
            if (ViewObject* c = ctx.state().find(kScanCrownObject)) c->visible = false;
        }
    }

    bool click(ToolContext& ctx, const std::optional<Pick>& pick, int button) override {
        if (button != 0 || !pick) return false;
        const ViewObject* o = ctx.state().find(pick->object);
        if (!o || o->soft_tissue) return false;
        const ScanPoint p{pick->scan()};
        ctx.edit("set the axis origin", [p](app::Case& c) { c.picks.axis_origin = p; });
        return true;
    }

    void update(ToolContext& ctx) override {
        ViewObject* o = ctx.state().find(kFusedObject);
        if (!o) return;
        auto axis = ctx.plan().output<app::AxisOutput>();
        const bool wanted = ctx.state().active_tool == key() && axis &&
                            axis->layer_field.size() == o->num_vertices;
        if (!wanted) {
            if (o->field_key == field_key_ && o->field.style == render::FieldStyle::Bands)
                o->field.style = render::FieldStyle::None;
            return;
        }
        const std::uint64_t k = ctx.plan().slot(StageId::Axis).revision | (1ull << 62);
        if (o->field_key != k) {
            o->gpu->set_field(axis->layer_field);
            o->field_key = field_key_ = k;
        }
        o->field.style = render::FieldStyle::Bands;
        o->field.bands = axis->layers;
    }

    void add_to_scene(const ToolContext& ctx, render::RenderScene& scene, float r) const override {
        const bool active = ctx.state().active_tool == key();
        const glm::vec3 pink(0.95f, 0.3f, 0.55f);
        if (auto a = ctx.plan().output<app::AxisOutput>()) {
            for (const auto& c : a->layer_centres) scene.markers.push_back({ui::to_glm(c), 0.55f * r, pink, true});
            double half = 8.0;
            if (const ViewObject* t = ctx.state().find(kFusedObject)) half = 0.6 * t->bounds.size().norm();
            render::Polyline line;
            const Eigen::Vector3d o = a->axis.origin, d = a->axis.direction;
            line.points = {ui::to_glm(o - half * d), ui::to_glm(o + half * d)};
            line.color = ctx.plan().stale(StageId::Axis) ? glm::vec4(0.95f, 0.6f, 0.4f, 0.7f)
                                                         : glm::vec4(0.95f, 0.3f, 0.55f, 1.0f);
            line.width_px = 3.0f;
            line.show_hidden = true;
            scene.polylines.push_back(std::move(line));
            if (active && (a->origin_used.mm - a->origin_pick.mm).norm() > 1e-6)
                scene.markers.push_back({ui::to_glm(a->origin_used.mm), 0.6f * r, {1.0f, 0.7f, 0.85f}, true});
        }
        if (const auto& p = ctx.plan().doc().picks.axis_origin; p && active)
            scene.markers.push_back({ui::to_glm(p->mm), 0.8f * r, pink, true});
    }

    void panel(ToolContext& ctx) override {
        ui::hint(help());
        ui::parameter_slider(ctx, app::ParamId::AxisLayers);
        const bool can = ctx.plan().has(StageId::Fusion) && !ctx.stage_running(StageId::Axis);
        if (ui::wide_button("Compute the long axis", can)) (void)run_action(ctx, "axis", {});
        if (!ctx.plan().has(StageId::Fusion)) ui::hint("Fuse the CT tooth with the scan first (Register).");
        ui::stage_line(ctx, StageId::Axis);
        if (auto a = ctx.plan().output<app::AxisOutput>()) {
            ImGui::Text("%zu layer centres, %d iteration(s)", a->layer_centres.size(), a->iterations);
            ImGui::Text("direction %.3f %.3f %.3f", a->axis.direction.x(), a->axis.direction.y(),
                        a->axis.direction.z());
            if (const auto& t = ctx.plan().truth())
                ImGui::TextDisabled("vs truth: %.2f deg", angle_to(a->axis.direction, t->axis_direction));
        }
    }

    nlohmann::json state_json(const ToolContext& ctx) const override {
        auto a = ctx.plan().output<app::AxisOutput>();
        nlohmann::json j = {{"object", kFusedObject},
                            {"has_axis", a != nullptr},
                            {"stale", ctx.plan().stale(StageId::Axis)},
                            {"layers", a ? a->layers : ctx.plan().doc().parameters.get_int(app::ParamId::AxisLayers)},
                            {"centres", a ? a->layer_centres.size() : 0},
                            {"iterations", a ? a->iterations : 0}};
        if (a) j["direction"] = {a->axis.direction.x(), a->axis.direction.y(), a->axis.direction.z()};
        j["angle_to_truth_deg"] = a && ctx.plan().truth() ? angle_to(a->axis.direction, ctx.plan().truth()->axis_direction) : -1.0;
        return j;
    }

  private:
    static double angle_to(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
        return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180.0 / M_PI;
    }
    std::uint64_t field_key_ = 0;
};

}  // namespace

std::unique_ptr<Tool> make_axis_tool() { return std::make_unique<AxisTool>(); }

}  // namespace crownprep::gui

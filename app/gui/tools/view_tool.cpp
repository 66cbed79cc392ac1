// The View tool: orbit, pan and pick; and the case's occlusal direction, which the named views
// and the later stages follow (estimated from the scan, editable here).

#include <imgui.h>

#include <cstdio>

#include "app/gui/tools/tool.h"
#include "app/gui/tools/tool_ui.h"

namespace crownprep::gui {

namespace {

class ViewTool final : public Tool {
  public:
    const char* key() const override { return "view"; }
    const char* label() const override { return "View"; }
    const char* help() const override {
        return "Orbit, pan and pick; set which way is occlusal.";
    }
    std::vector<ToolAction> actions() const override {
        return {{"occlusal", 1, 3, "flip | view | X Y Z",
                 "set the occlusal direction: flip it, take the current view direction, or give it"}};
    }

    geo::Result<void> run_action(ToolContext& ctx, const std::string& name,
                                 const std::vector<std::string>& args) override {
        if (name != "occlusal") return Tool::run_action(ctx, name, args);
        Eigen::Vector3d d = ctx.plan().occlusal();
        if (args[0] == "flip" && args.size() == 1) {
            d = -d;
        } else if (args[0] == "view" && args.size() == 1) {
            const glm::vec3 f = -ctx.state().camera.forward();
            d = Eigen::Vector3d(f.x, f.y, f.z);
        } else if (args.size() == 3) {
            char* end = nullptr;
            for (int k = 0; k < 3; ++k) {
                d[k] = std::strtod(args[static_cast<std::size_t>(k)].c_str(), &end);
                if (*end) return geo::make_error(geo::ErrorCode::InvalidInput, "occlusal: X Y Z must be numbers");
            }
        } else {
            return geo::make_error(geo::ErrorCode::InvalidInput, "occlusal: flip, view, or X Y Z");
        }
        if (!(d.norm() > 1e-9))
            return geo::make_error(geo::ErrorCode::InvalidInput, "occlusal: the direction is zero");
        set_occlusal(ctx, d.normalized());
        return {};
    }

    void panel(ToolContext& ctx) override {
        ui::hint("Orbit (left-drag), pan (right-drag), zoom (wheel); a click picks a surface point. "
                 "Choose a tool to plan.");
        ui::heading("ORIENTATION");
        const Eigen::Vector3d d = ctx.plan().occlusal();
        ImGui::Text("occlusal  %.2f %.2f %.2f", d.x(), d.y(), d.z());
        if (ctx.plan().doc().orientation.occlusal) {
            ImGui::TextDisabled("set in the case");
        } else if (auto s = ctx.plan().output<app::ScanOutput>()) {
            ImGui::TextDisabled("estimated: %s (confidence %.2f)", s->occlusal_method.c_str(),
                                s->occlusal_confidence);
        }
        if (ImGui::Button("Flip")) set_occlusal(ctx, -d);
        ImGui::SameLine();
        if (ImGui::Button("Use the view direction")) {
            const glm::vec3 f = -ctx.state().camera.forward();
            set_occlusal(ctx, Eigen::Vector3d(f.x, f.y, f.z).normalized());
        }
        if (ctx.plan().doc().orientation.occlusal) {
            ImGui::SameLine();
            if (ImGui::Button("Estimate"))
                ctx.edit("estimate the occlusal direction", [](app::Case& c) { c.orientation.occlusal.reset(); });
        }
    }

  private:
    static void set_occlusal(ToolContext& ctx, const Eigen::Vector3d& d) {
        ctx.edit("set the occlusal direction", [&](app::Case& c) { c.orientation.occlusal = d; });
        ctx.state().camera.set_frame(ui::to_glm(d), glm::vec3(1, 0, 0));
        ctx.state().queue(CommandKind::SetView, "occlusal");
    }
};

}  // namespace

std::unique_ptr<Tool> make_view_tool() { return std::make_unique<ViewTool>(); }

}  // namespace crownprep::gui

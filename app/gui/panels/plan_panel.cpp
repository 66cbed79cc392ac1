// The PLAN panel (right): the tools in workflow order, the active tool's panel, and every stage
// of the plan with its status (current, stale, running, failed).

#include <imgui.h>

#include <algorithm>

#include "app/case/stages.h"
#include "app/gui/panels/panels.h"
#include "app/gui/plan_view.h"
#include "app/gui/tools/tool.h"
#include "app/gui/tools/tool_ui.h"

namespace crownprep::gui {

void plan_panel(AppState& state, ToolSet& tools, ToolContext& ctx, const PanelLayout& layout) {
    const float margin = 12.0f * layout.scale, width = layout.plan_width * layout.scale;
    const ImGuiViewport* vp = ImGui::GetMainViewport();
    ImGui::SetNextWindowPos(ImVec2(vp->WorkPos.x + vp->WorkSize.x - width - margin, vp->WorkPos.y + margin),
                            ImGuiCond_Always);
    ImGui::SetNextWindowSizeConstraints(ImVec2(width, 0),
                                        ImVec2(width, vp->WorkSize.y - layout.status_height - 2 * margin));
    ImGui::Begin("Plan", nullptr,
                 ImGuiWindowFlags_NoMove | ImGuiWindowFlags_AlwaysAutoResize | ImGuiWindowFlags_NoCollapse |
                     ImGuiWindowFlags_NoTitleBar | ImGuiWindowFlags_NoSavedSettings);
    ui::heading("PLAN");
    // The tools in workflow order, wrapped onto as many rows as the panel needs.
    const float right = ImGui::GetWindowPos().x + ImGui::GetWindowContentRegionMax().x;
    bool first = true;
    for (const auto& t : tools.tools()) {
        if (!first) {
            const float next = ImGui::GetItemRectMax().x + 2.0f * layout.scale +
                               ImGui::CalcTextSize(t->label()).x + 2.0f * ImGui::GetStyle().FramePadding.x;
            if (next < right) ImGui::SameLine(0, 2.0f * layout.scale);
        }
        first = false;
        const bool active = state.active_tool == t->key();
        if (active) ImGui::PushStyleColor(ImGuiCol_Button, ImGui::GetStyle().Colors[ImGuiCol_ButtonActive]);
        if (ImGui::Button(t->label())) state.queue(CommandKind::Tool, t->key());
        if (ImGui::IsItemHovered()) ImGui::SetTooltip("%s", t->help());
        if (active) ImGui::PopStyleColor();
    }
    // One click from an opened case to the robot's result: what `crownprep run` does.
    // (Staleness runs downstream, and each test hashes the stage's inputs: stop at the first.)
    const auto& stages = app::all_stages();
    const bool any_stale = std::any_of(stages.begin(), stages.end(),
                                       [&](app::StageId s) { return state.plan.stale(s); });
    if (state.run_whole_plan) {
        ui::wide_button("Bringing the plan up to date ...", false);
    } else if (any_stale && state.has_case) {
        if (ui::wide_button("Bring the plan up to date")) state.queue(CommandKind::RunWholePlan);
        if (ImGui::IsItemHovered())
            ImGui::SetTooltip(
                "Run every stale stage in order, as 'crownprep run' does; it stops at a "
                "stage that lacks a pick or fails, and the log says why.");
    }
    tools.active(state).panel(ctx);
    if (ImGui::CollapsingHeader("Stages")) {
        if (ImGui::BeginTable("stages", 3, ImGuiTableFlags_SizingStretchProp | ImGuiTableFlags_RowBg)) {
            for (app::StageId s : app::all_stages()) {
                ImGui::TableNextRow();
                ImGui::TableNextColumn();
                ImGui::Text("%zu", app::index(s) + 1);
                ImGui::TableNextColumn();
                ImGui::TextUnformatted(app::stage_title(s));
                ImGui::TableNextColumn();
                const std::string st = stage_status(state, s);
                const ImVec4 c = st == "current" ? ImVec4(0.55f, 0.8f, 0.6f, 1)
                                 : st == "stale"  ? ImVec4(0.95f, 0.75f, 0.35f, 1)
                                 : st == "failed" ? ImVec4(1.0f, 0.55f, 0.45f, 1)
                                 : st == "running" ? ImVec4(0.55f, 0.9f, 0.9f, 1)
                                                   : ImGui::GetStyle().Colors[ImGuiCol_TextDisabled];
                ImGui::TextColored(c, "%s", st.c_str());
                if (ImGui::IsItemHovered() && !state.stage_error[app::index(s)].empty())
                    ImGui::SetTooltip("%s", state.stage_error[app::index(s)].c_str());
            }
            ImGui::EndTable();
        }
    }
    ImGui::End();
}

}  // namespace crownprep::gui

#include <imgui.h>

#include "app/gui/panels/panels.h"

namespace crownprep::gui {

void log_panel(AppState& state, const PanelLayout& layout) {
    const ImGuiViewport* vp = ImGui::GetMainViewport();
    const float margin = 12.0f * layout.scale;
    const ImVec2 size(460.0f * layout.scale, 190.0f * layout.scale);
    // Bottom-right of the 3-D view, left of the PLAN panel, anchored by its bottom-right corner
    // (pivot 1, 1): collapsed, its title bar sits at the bottom instead of across the panel.
    ImGui::SetNextWindowPos(
        ImVec2(vp->WorkPos.x + vp->WorkSize.x - (layout.plan_width * layout.scale + 2 * margin),
               vp->WorkPos.y + vp->WorkSize.y - layout.status_height - margin),
        ImGuiCond_Always, ImVec2(1.0f, 1.0f));
    ImGui::SetNextWindowSize(size, ImGuiCond_Always);
    ImGui::SetNextWindowCollapsed(true, ImGuiCond_FirstUseEver);
    if (!ImGui::Begin("Log", nullptr, ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoSavedSettings)) {
        ImGui::End();
        return;
    }
    if (ImGui::SmallButton("Clear")) state.log.clear();
    ImGui::Separator();
    ImGui::BeginChild("##log_lines", ImVec2(0, 0), false, ImGuiWindowFlags_HorizontalScrollbar);
    for (const auto& e : state.log.entries()) {
        ImVec4 col = e.level == LogLevel::Error     ? ImVec4(1.0f, 0.52f, 0.47f, 1.0f)
                     : e.level == LogLevel::Warning ? ImVec4(1.0f, 0.80f, 0.42f, 1.0f)
                                                    : ImVec4(0.78f, 0.82f, 0.86f, 1.0f);
        ImGui::TextDisabled("%7.1fs", e.time_s);
        ImGui::SameLine();
        ImGui::PushStyleColor(ImGuiCol_Text, col);
        ImGui::TextUnformatted(e.text.c_str());
        ImGui::PopStyleColor();
    }
    if (ImGui::GetScrollY() >= ImGui::GetScrollMaxY() - 4.0f) ImGui::SetScrollHereY(1.0f);
    ImGui::EndChild();
    ImGui::End();
}

void progress_overlay(AppState& state, const PanelLayout& layout) {
    if (!state.load.running()) return;
    const ImGuiViewport* vp = ImGui::GetMainViewport();
    ImGui::SetNextWindowPos(ImVec2(vp->WorkPos.x + 0.5f * vp->WorkSize.x, vp->WorkPos.y + 0.5f * vp->WorkSize.y),
                            ImGuiCond_Always, ImVec2(0.5f, 0.5f));
    ImGui::SetNextWindowSize(ImVec2(380.0f * layout.scale, 0));
    ImGui::Begin("##progress", nullptr,
                 ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoSavedSettings);
    ImGui::TextUnformatted(state.load.title().c_str());
    ImGui::TextDisabled("%s", state.load.phase().c_str());
    ImGui::ProgressBar(state.load.progress(), ImVec2(-1, 0));
    if (ImGui::Button("Cancel", ImVec2(-1, 0))) state.load.cancel();
    ImGui::End();
}

}  // namespace crownprep::gui

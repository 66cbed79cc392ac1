#include <imgui.h>

#include "app/case/stages.h"
#include "app/gui/panels/panels.h"

namespace crownprep::gui {

namespace {
std::string thousands(std::size_t n) {
    std::string s = std::to_string(n);
    for (int i = static_cast<int>(s.size()) - 3; i > 0; i -= 3) s.insert(static_cast<std::size_t>(i), ",");
    return s;
}
}  // namespace

void status_bar(AppState& state, const PanelLayout& layout) {
    const ImGuiViewport* vp = ImGui::GetMainViewport();
    ImGui::SetNextWindowPos(ImVec2(vp->WorkPos.x, vp->WorkPos.y + vp->WorkSize.y - layout.status_height));
    ImGui::SetNextWindowSize(ImVec2(vp->WorkSize.x, layout.status_height));
    ImGui::PushStyleVar(ImGuiStyleVar_WindowRounding, 0.0f);
    ImGui::PushStyleVar(ImGuiStyleVar_WindowPadding, ImVec2(12.0f * layout.scale, 6.0f * layout.scale));
    ImGui::PushStyleColor(ImGuiCol_WindowBg, ImVec4(0.075f, 0.09f, 0.11f, 0.96f));
    ImGui::Begin("##status", nullptr,
                 ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoSavedSettings |
                     ImGuiWindowFlags_NoBringToFrontOnFocus | ImGuiWindowFlags_NoFocusOnAppearing);

    if (state.objects.empty()) ImGui::TextDisabled("Nothing loaded");
    else
        ImGui::Text("%s  ·  %zu object%s  ·  %s triangles", state.loaded_label.c_str(), state.objects.size(),
                    state.objects.size() == 1 ? "" : "s", thousands(state.total_triangles()).c_str());

    ImGui::SameLine(0, 28.0f * layout.scale);
    bool shown_job = false;
    if (state.load.running()) {
        ImGui::TextUnformatted(state.load.phase().c_str());
        ImGui::SameLine();
        ImGui::ProgressBar(state.load.progress(), ImVec2(180.0f * layout.scale, 0));
        ImGui::SameLine();
        if (ImGui::SmallButton("Cancel")) state.load.cancel();
        shown_job = true;
    }
    for (app::StageId s : app::all_stages()) {
        if (shown_job || !state.jobs.running(s)) continue;
        ImGui::Text("%s: %s", state.jobs.label(s).c_str(), state.jobs.phase(s).c_str());
        ImGui::SameLine();
        ImGui::ProgressBar(state.jobs.progress(s), ImVec2(180.0f * layout.scale, 0));
        ImGui::SameLine();
        ImGui::PushID(static_cast<int>(app::index(s)));
        if (ImGui::SmallButton("Cancel")) state.jobs.cancel(s);
        ImGui::PopID();
        shown_job = true;
    }
    if (!shown_job && state.last_pick) {
        const Pick& p = *state.last_pick;
        ImGui::Text("Pick  x %.3f  y %.3f  z %.3f mm  on %s", p.point.x, p.point.y, p.point.z, p.object.c_str());
    }

    if (const LogEntry* e = state.log.latest_problem()) {
        ImGui::SameLine(0, 28.0f * layout.scale);
        ImVec4 col = e->level == LogLevel::Error ? ImVec4(1.0f, 0.50f, 0.45f, 1.0f) : ImVec4(1.0f, 0.80f, 0.40f, 1.0f);
        std::string first_line = e->text.substr(0, e->text.find('\n'));
        if (first_line.size() > 90) first_line = first_line.substr(0, 87) + "...";
        ImGui::TextColored(col, "%s", first_line.c_str());
        if (ImGui::IsItemHovered()) ImGui::SetTooltip("%s", e->text.c_str());
        ImGui::SameLine();
        if (ImGui::SmallButton("x")) state.log.dismiss_problems();
    }

    char fps[48];
    std::snprintf(fps, sizeof fps, "%.0f fps  %.1f ms", state.fps, state.frame_ms);
    ImGui::SameLine(ImGui::GetWindowWidth() - ImGui::CalcTextSize(fps).x - 14.0f * layout.scale);
    ImGui::TextDisabled("%s", fps);
    ImGui::End();
    ImGui::PopStyleColor();
    ImGui::PopStyleVar(2);
}

}  // namespace crownprep::gui

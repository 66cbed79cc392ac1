// The two questions the window asks: save before closing, and restore a recovered document.

#include <imgui.h>

#include "app/gui/panels/panels.h"

namespace crownprep::gui {

CloseChoice close_dialog(AppState& state, bool open_now) {
    if (open_now) ImGui::OpenPopup("Unsaved changes");
    CloseChoice choice = CloseChoice::Undecided;
    ImGui::SetNextWindowPos(ImGui::GetMainViewport()->GetCenter(), ImGuiCond_Always, ImVec2(0.5f, 0.5f));
    if (ImGui::BeginPopupModal("Unsaved changes", nullptr,
                               ImGuiWindowFlags_AlwaysAutoResize | ImGuiWindowFlags_NoSavedSettings)) {
        ImGui::Text("Save the changes to '%s' before closing?",
                    state.case_file.empty() ? state.plan.doc().name.c_str()
                                            : state.case_file.filename().string().c_str());
        if (state.case_file.empty()) ImGui::TextDisabled("It has no file yet: Save As in the CASE panel first.");
        ImGui::Spacing();
        if (!state.case_file.empty() && ImGui::Button("Save")) choice = CloseChoice::Save;
        ImGui::SameLine();
        if (ImGui::Button("Don't save")) choice = CloseChoice::Discard;
        ImGui::SameLine();
        if (ImGui::Button("Cancel")) choice = CloseChoice::Cancel;
        if (choice != CloseChoice::Undecided) ImGui::CloseCurrentPopup();
        ImGui::EndPopup();
    }
    return choice;
}

RecoveryChoice recovery_banner(const std::string& what, const PanelLayout& layout) {
    RecoveryChoice choice = RecoveryChoice::Undecided;
    const ImGuiViewport* vp = ImGui::GetMainViewport();
    ImGui::SetNextWindowPos(ImVec2(vp->WorkPos.x + 0.5f * vp->WorkSize.x, vp->WorkPos.y + 14.0f * layout.scale),
                            ImGuiCond_Always, ImVec2(0.5f, 0.0f));
    ImGui::PushStyleColor(ImGuiCol_WindowBg, ImVec4(0.30f, 0.22f, 0.10f, 0.96f));
    ImGui::Begin("##recovery", nullptr,
                 ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_AlwaysAutoResize | ImGuiWindowFlags_NoSavedSettings |
                     ImGuiWindowFlags_NoMove);
    ImGui::TextUnformatted(what.c_str());
    ImGui::SameLine();
    if (ImGui::Button("Restore")) choice = RecoveryChoice::Restore;
    ImGui::SameLine();
    if (ImGui::Button("Discard")) choice = RecoveryChoice::Discard;
    ImGui::End();
    ImGui::PopStyleColor();
    return choice;
}

}  // namespace crownprep::gui

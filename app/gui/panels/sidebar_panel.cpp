#include <imgui.h>

#include <array>
#include <cstdio>
#include <cstring>

#include "app/gui/panels/panels.h"

namespace crownprep::gui {

namespace {

/// Text fields need stable char buffers in ImGui 1.86 (no std::string overload without imgui_stdlib).
struct TextFields {
    std::array<char, 1024> open{};
    std::array<char, 1024> save{};
    std::array<char, 1024> screenshot{};
    bool initialised = false;
};
TextFields g_fields;

void copy_to(std::array<char, 1024>& dst, const std::string& s) {
    std::snprintf(dst.data(), dst.size(), "%s", s.c_str());
}

void section_title(const char* text) {
    ImGui::Spacing();
    ImGui::PushStyleColor(ImGuiCol_Text, ImVec4(0.55f, 0.78f, 0.80f, 1.0f));
    ImGui::TextUnformatted(text);
    ImGui::PopStyleColor();
    ImGui::Separator();
}

void open_section(AppState& state) {
    section_title("OPEN");
    ImGui::SetNextItemWidth(-1);
    bool enter = ImGui::InputTextWithHint("##open_path", "case.json, mesh (STL, PLY, OBJ, glTF) or CBCT (DICOM, NRRD, NIfTI)",
                                          g_fields.open.data(), g_fields.open.size(),
                                          ImGuiInputTextFlags_EnterReturnsTrue);
    state.open_path = g_fields.open.data();
    const bool busy = state.load.running();
    if (busy) ImGui::BeginDisabled();
    if ((ImGui::Button("Open") || enter) && !state.open_path.empty()) state.queue(CommandKind::Open, state.open_path);
    ImGui::SameLine();
    if (ImGui::Button("Sample case")) state.queue(CommandKind::OpenSample);
    if (busy) ImGui::EndDisabled();
    ImGui::SameLine();
    ImGui::TextDisabled("or drop files here");
}

void case_section(AppState& state) {
    section_title("CASE");
    if (!state.has_case && state.case_file.empty()) {
        ImGui::TextDisabled("No case file: Save As makes one from what is open.");
    } else {
        ImGui::TextUnformatted(state.plan.doc().name.c_str());
        ImGui::TextDisabled("%s%s", state.case_file.filename().string().c_str(),
                            state.modified() ? "  (unsaved changes)" : "");
    }
    if (ImGui::Button("Save  (Ctrl+S)") && !state.case_file.empty()) state.queue(CommandKind::Save);
    ImGui::SameLine();
    const bool can_undo = state.history.can_undo(), can_redo = state.history.can_redo();
    if (!can_undo) ImGui::BeginDisabled();
    if (ImGui::Button("Undo")) state.queue(CommandKind::Undo);
    if (ImGui::IsItemHovered() && can_undo) ImGui::SetTooltip("Ctrl+Z: %s", state.history.undo_label().c_str());
    if (!can_undo) ImGui::EndDisabled();
    ImGui::SameLine();
    if (!can_redo) ImGui::BeginDisabled();
    if (ImGui::Button("Redo")) state.queue(CommandKind::Redo);
    if (ImGui::IsItemHovered() && can_redo) ImGui::SetTooltip("Ctrl+Shift+Z: %s", state.history.redo_label().c_str());
    if (!can_redo) ImGui::EndDisabled();
    ImGui::SetNextItemWidth(-ImGui::CalcTextSize("Save As").x - 3 * ImGui::GetStyle().FramePadding.x);
    const bool enter = ImGui::InputTextWithHint("##save_path", "save as: /path/case.json", g_fields.save.data(),
                                                g_fields.save.size(), ImGuiInputTextFlags_EnterReturnsTrue);
    state.save_path = g_fields.save.data();
    ImGui::SameLine();
    if ((ImGui::Button("Save As") || enter) && !state.save_path.empty()) state.queue(CommandKind::SaveAs, state.save_path);
    ImGui::Checkbox("Results follow their inputs", &state.auto_follow);
    if (ImGui::IsItemHovered())
        ImGui::SetTooltip("A stage computed before is computed again by itself when its inputs change");
}

void scene_section(AppState& state) {
    section_title("SCENE");
    if (state.objects.empty()) {
        ImGui::TextDisabled("Nothing loaded yet.");
        return;
    }
    for (std::size_t i = 0; i < state.objects.size(); ++i) {
        ViewObject& o = state.objects[i];
        ImGui::PushID(static_cast<int>(i));
        if (ImGui::Checkbox("##visible", &o.visible)) state.visibility[o.name] = o.visible;
        if (ImGui::IsItemHovered()) ImGui::SetTooltip("Show or hide");
        ImGui::SameLine();
        ImGui::ColorEdit3("##color", &o.material.color.x,
                          ImGuiColorEditFlags_NoInputs | ImGuiColorEditFlags_NoLabel);
        ImGui::SameLine();
        if (!o.visible) ImGui::PushStyleColor(ImGuiCol_Text, ImGui::GetStyle().Colors[ImGuiCol_TextDisabled]);
        ImGui::TextUnformatted(o.name.c_str());
        if (!o.visible) ImGui::PopStyleColor();
        if (ImGui::IsItemHovered())
            ImGui::SetTooltip("%s\n%zu vertices, %zu triangles", o.source.string().c_str(), o.num_vertices,
                              o.num_triangles);
        ImGui::SameLine(ImGui::GetContentRegionMax().x - ImGui::CalcTextSize("Fit").x -
                        2 * ImGui::GetStyle().FramePadding.x);
        if (ImGui::SmallButton("Fit")) state.queue(CommandKind::Fit, o.name);
        ImGui::Indent(ImGui::GetFrameHeight() + ImGui::GetStyle().ItemSpacing.x);
        ImGui::SetNextItemWidth(-1);
        ImGui::SliderFloat("##opacity", &o.material.opacity, 0.0f, 1.0f, "opacity %.2f");
        ImGui::Unindent(ImGui::GetFrameHeight() + ImGui::GetStyle().ItemSpacing.x);
        ImGui::PopID();
    }
}

void view_section(AppState& state) {
    section_title("VIEW");
    const char* names[] = {"iso", "occlusal", "buccal", "lingual", "mesial", "distal"};
    const char* labels[] = {"Iso", "Occlusal", "Buccal", "Lingual", "Mesial", "Distal"};
    const float w = (ImGui::GetContentRegionAvail().x - 2 * ImGui::GetStyle().ItemSpacing.x) / 3.0f;
    for (int i = 0; i < 6; ++i) {
        if (i % 3) ImGui::SameLine();
        if (ImGui::Button(labels[i], ImVec2(w, 0))) state.queue(CommandKind::SetView, names[i]);
    }
    if (ImGui::Button("Fit all  (F)", ImVec2(-1, 0))) state.queue(CommandKind::Fit);
}

void section_section(AppState& state) {
    section_title("SECTION");
    ImGui::Checkbox("Cut the view", &state.clip.enabled);
    if (!state.clip.enabled) ImGui::BeginDisabled();
    const char* planes[] = {"Mesio-distal cut (x)", "Bucco-lingual cut (y)", "Horizontal cut (z)"};
    ImGui::SetNextItemWidth(-1);
    ImGui::Combo("##clip_axis", &state.clip.axis, planes, 3);
    ImGui::SetNextItemWidth(-ImGui::CalcTextSize("Flip").x - ImGui::GetFrameHeight() - 2 * ImGui::GetStyle().ItemSpacing.x);
    ImGui::SliderFloat("##clip_pos", &state.clip.position, 0.0f, 1.0f, "position %.2f");
    ImGui::SameLine();
    ImGui::Checkbox("Flip", &state.clip.flip);
    if (!state.clip.enabled) ImGui::EndDisabled();
}

void picks_section(AppState& state) {
    section_title("PICKED POINT");
    if (!state.last_pick) {
        ImGui::TextDisabled("Click on a surface to measure a point.");
        return;
    }
    const Pick& p = *state.last_pick;
    ImGui::Text("x %9.3f   y %9.3f   z %9.3f  mm", p.point.x, p.point.y, p.point.z);
    ImGui::TextDisabled("on %s, triangle %u", p.object.c_str(), p.triangle);
    if (state.picks.size() >= 2) {
        const Pick& q = state.picks[state.picks.size() - 2];
        ImGui::Text("distance to previous  %.3f mm", glm::distance(p.point, q.point));
    }
    if (ImGui::SmallButton("Clear picks")) state.queue(CommandKind::ClearPicks);
}

void screenshot_section(AppState& state) {
    section_title("SCREENSHOT");
    ImGui::SetNextItemWidth(-1);
    ImGui::InputText("##shot", g_fields.screenshot.data(), g_fields.screenshot.size());
    state.screenshot_path = g_fields.screenshot.data();
    if (ImGui::Button("Save PNG  (F12)", ImVec2(-1, 0)) && !state.screenshot_path.empty())
        state.queue(CommandKind::Screenshot, state.screenshot_path);
}

}  // namespace

void sidebar_panel(AppState& state, const PanelLayout& layout) {
    if (!g_fields.initialised) {
        copy_to(g_fields.open, state.open_path);
        copy_to(g_fields.save, state.save_path);
        copy_to(g_fields.screenshot, state.screenshot_path);
        g_fields.initialised = true;
    }
    const float margin = 12.0f * layout.scale;
    const ImGuiViewport* vp = ImGui::GetMainViewport();
    ImGui::SetNextWindowPos(ImVec2(vp->WorkPos.x + margin, vp->WorkPos.y + margin), ImGuiCond_Always);
    ImGui::SetNextWindowSizeConstraints(ImVec2(layout.sidebar_width, 0),
                                        ImVec2(layout.sidebar_width, vp->WorkSize.y - layout.status_height - 2 * margin));
    ImGui::Begin("crownprep", nullptr,
                 ImGuiWindowFlags_NoMove | ImGuiWindowFlags_AlwaysAutoResize | ImGuiWindowFlags_NoCollapse |
                     ImGuiWindowFlags_NoTitleBar | ImGuiWindowFlags_NoSavedSettings);
    ImGui::PushStyleColor(ImGuiCol_Text, ImVec4(0.96f, 0.95f, 0.92f, 1.0f));
    ImGui::TextUnformatted("crownprep");
    ImGui::PopStyleColor();
    ImGui::SameLine();
    ImGui::TextDisabled("full-crown preparation viewer");
    open_section(state);
    case_section(state);
    scene_section(state);
    view_section(state);
    section_section(state);
    picks_section(state);
    screenshot_section(state);
    ImGui::End();
}

}  // namespace crownprep::gui

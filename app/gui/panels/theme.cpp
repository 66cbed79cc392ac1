#include <imgui.h>

#include "app/gui/panels/panels.h"

namespace crownprep::gui {

void apply_theme(float scale) {
    ImGuiStyle& s = ImGui::GetStyle();
    ImGui::StyleColorsDark(&s);
    s.WindowRounding = 8.0f;
    s.ChildRounding = 6.0f;
    s.FrameRounding = 5.0f;
    s.GrabRounding = 5.0f;
    s.PopupRounding = 6.0f;
    s.ScrollbarRounding = 6.0f;
    s.TabRounding = 5.0f;
    s.WindowBorderSize = 0.0f;
    s.FrameBorderSize = 0.0f;
    s.WindowPadding = ImVec2(14, 12);
    s.FramePadding = ImVec2(8, 5);
    s.ItemSpacing = ImVec2(8, 7);
    s.ItemInnerSpacing = ImVec2(6, 5);
    s.IndentSpacing = 14.0f;
    s.GrabMinSize = 12.0f;
    s.WindowTitleAlign = ImVec2(0.0f, 0.5f);
    ImVec4* c = s.Colors;
    const ImVec4 text(0.90f, 0.92f, 0.94f, 1.0f);
    const ImVec4 accent(0.28f, 0.70f, 0.74f, 1.0f);      // calm teal
    const ImVec4 accent_hi(0.36f, 0.80f, 0.84f, 1.0f);
    c[ImGuiCol_Text] = text;
    c[ImGuiCol_TextDisabled] = ImVec4(0.55f, 0.60f, 0.66f, 1.0f);
    c[ImGuiCol_WindowBg] = ImVec4(0.105f, 0.125f, 0.150f, 0.90f);
    c[ImGuiCol_ChildBg] = ImVec4(0.0f, 0.0f, 0.0f, 0.0f);
    c[ImGuiCol_PopupBg] = ImVec4(0.12f, 0.14f, 0.17f, 0.98f);
    c[ImGuiCol_Border] = ImVec4(0.25f, 0.29f, 0.34f, 0.6f);
    c[ImGuiCol_FrameBg] = ImVec4(0.18f, 0.21f, 0.25f, 1.0f);
    c[ImGuiCol_FrameBgHovered] = ImVec4(0.22f, 0.26f, 0.31f, 1.0f);
    c[ImGuiCol_FrameBgActive] = ImVec4(0.25f, 0.30f, 0.36f, 1.0f);
    c[ImGuiCol_TitleBg] = ImVec4(0.09f, 0.11f, 0.13f, 0.95f);
    c[ImGuiCol_TitleBgActive] = ImVec4(0.11f, 0.13f, 0.16f, 0.95f);
    c[ImGuiCol_TitleBgCollapsed] = ImVec4(0.09f, 0.11f, 0.13f, 0.80f);
    c[ImGuiCol_MenuBarBg] = ImVec4(0.10f, 0.12f, 0.14f, 1.0f);
    c[ImGuiCol_ScrollbarBg] = ImVec4(0.0f, 0.0f, 0.0f, 0.0f);
    c[ImGuiCol_ScrollbarGrab] = ImVec4(0.28f, 0.32f, 0.37f, 1.0f);
    c[ImGuiCol_CheckMark] = accent_hi;
    c[ImGuiCol_SliderGrab] = accent;
    c[ImGuiCol_SliderGrabActive] = accent_hi;
    c[ImGuiCol_Button] = ImVec4(0.20f, 0.24f, 0.29f, 1.0f);
    c[ImGuiCol_ButtonHovered] = ImVec4(0.24f, 0.42f, 0.46f, 1.0f);
    c[ImGuiCol_ButtonActive] = ImVec4(0.26f, 0.55f, 0.59f, 1.0f);
    c[ImGuiCol_Header] = ImVec4(0.17f, 0.20f, 0.24f, 1.0f);
    c[ImGuiCol_HeaderHovered] = ImVec4(0.22f, 0.30f, 0.34f, 1.0f);
    c[ImGuiCol_HeaderActive] = ImVec4(0.24f, 0.40f, 0.44f, 1.0f);
    c[ImGuiCol_Separator] = ImVec4(0.25f, 0.29f, 0.34f, 0.8f);
    c[ImGuiCol_PlotHistogram] = accent;
    c[ImGuiCol_TextSelectedBg] = ImVec4(0.28f, 0.70f, 0.74f, 0.35f);
    c[ImGuiCol_ResizeGrip] = ImVec4(0, 0, 0, 0);
    s.ScaleAllSizes(scale);
}

}  // namespace crownprep::gui

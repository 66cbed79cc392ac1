#include "app/gui/tools/tool_ui.h"

#include <imgui.h>

#include <cstdio>

#include "app/case/stages.h"
#include "app/gui/plan_view.h"

namespace crownprep::gui::ui {

void heading(const char* text) {
    ImGui::Spacing();
    ImGui::PushStyleColor(ImGuiCol_Text, ImVec4(0.55f, 0.78f, 0.80f, 1.0f));
    ImGui::TextUnformatted(text);
    ImGui::PopStyleColor();
    ImGui::Separator();
}

void hint(const char* text) {
    ImGui::PushTextWrapPos(0.0f);
    ImGui::TextDisabled("%s", text);
    ImGui::PopTextWrapPos();
}

bool wide_button(const char* label, bool enabled) {
    if (!enabled) ImGui::BeginDisabled();
    const bool pressed = ImGui::Button(label, ImVec2(-1, 0));
    if (!enabled) ImGui::EndDisabled();
    return pressed;
}

void stage_line(ToolContext& ctx, app::StageId s) {
    const AppState& st = ctx.state();
    const char* status = stage_status(st, s);
    const std::string name = app::stage_title(s);
    if (st.jobs.running(s)) {
        ImGui::TextColored(ImVec4(0.55f, 0.9f, 0.9f, 1), "%s: %s", name.c_str(),
                           st.jobs.phase(s).c_str());
        ImGui::ProgressBar(st.jobs.progress(s), ImVec2(-1, 0));
        return;
    }
    const std::string& err = st.stage_error[app::index(s)];
    if (!err.empty() && st.plan.stale(s)) {
        ImGui::PushTextWrapPos(0.0f);
        ImGui::TextColored(ImVec4(1.0f, 0.55f, 0.45f, 1), "%s", err.c_str());
        ImGui::PopTextWrapPos();
        return;
    }
    if (!st.plan.has(s)) return;
    const ImVec4 colour = std::string(status) == "stale" ? ImVec4(0.95f, 0.75f, 0.35f, 1)
                                                         : ImVec4(0.55f, 0.8f, 0.6f, 1);
    ImGui::TextColored(colour, "%s: %s (%.2f s)", name.c_str(), status, st.plan.slot(s).seconds);
}

bool parameter_slider(ToolContext& ctx, app::ParamId id) {
    const app::ParameterSpec& s = app::spec(id);
    const double now = ctx.plan().doc().parameters.get(id);
    bool changed = false;
    ImGui::PushID(s.key);
    ImGui::SetNextItemWidth(-1);
    if (s.kind == app::ParamKind::Choice) {
        int v = static_cast<int>(now);
        if (ImGui::BeginCombo("##choice", s.choices[static_cast<std::size_t>(v)])) {
            for (std::size_t i = 0; i < s.choices.size(); ++i)
                if (ImGui::Selectable(s.choices[i], static_cast<int>(i) == v)) {
                    ctx.edit(std::string("set ") + s.key, [&](app::Case& c) {
                        (void)c.parameters.set(id, static_cast<double>(i));
                    });
                    changed = true;
                }
            ImGui::EndCombo();
        }
    } else {
        float v = static_cast<float>(now);
        char fmt[64];
        std::snprintf(fmt, sizeof fmt, "%s  %s", s.label, s.format);
        const bool moved =
            s.kind == app::ParamKind::Integer
                ? [&] {
                      int iv = static_cast<int>(now);
                      const bool m = ImGui::SliderInt("##v", &iv, static_cast<int>(s.min),
                                                      static_cast<int>(s.max), fmt);
                      v = static_cast<float>(iv);
                      return m;
                  }()
                : ImGui::SliderFloat("##v", &v, static_cast<float>(s.min), static_cast<float>(s.max), fmt);
        if (ImGui::IsItemActivated()) ctx.begin_edit(std::string("set ") + s.key);
        if (moved) {
            ctx.change([&](app::Case& c) { (void)c.parameters.set(id, static_cast<double>(v)); });
            changed = true;
        }
        if (ImGui::IsItemDeactivated()) ctx.end_edit();
        if (ImGui::IsItemHovered()) ImGui::SetTooltip("%s", s.help);
    }
    ImGui::PopID();
    return changed;
}

int nearest_on_screen(const std::vector<Eigen::Vector3d>& points, const glm::dvec2& cursor,
                      const std::function<glm::dvec2(const Eigen::Vector3d&)>& screen_of,
                      double radius_px) {
    int best = -1;
    double best_d = radius_px;
    for (std::size_t i = 0; i < points.size(); ++i) {
        const double d = glm::distance(screen_of(points[i]), cursor);
        if (d < best_d) {
            best_d = d;
            best = static_cast<int>(i);
        }
    }
    return best;
}

void point_labels(const ToolContext& ctx, const std::vector<Eigen::Vector3d>& points,
                  const glm::vec3& color) {
    if (!ctx.screen_of || !ImGui::GetCurrentContext()) return;
    ImDrawList* dl = ImGui::GetBackgroundDrawList();
    for (std::size_t i = 0; i < points.size(); ++i) {
        const glm::dvec2 s = ctx.screen_of(points[i]);
        char text[32];
        std::snprintf(text, sizeof text, "%zu", i + 1);
        const ImVec2 at(static_cast<float>(s.x) + 8, static_cast<float>(s.y) - 20);
        const ImVec2 sz = ImGui::CalcTextSize(text);
        dl->AddRectFilled(ImVec2(at.x - 3, at.y - 1), ImVec2(at.x + sz.x + 3, at.y + sz.y + 1),
                          ImGui::GetColorU32(ImVec4(0.08f, 0.09f, 0.11f, 0.8f)), 4.0f);
        dl->AddText(at, ImGui::GetColorU32(ImVec4(color.r, color.g, color.b, 1)), text);
    }
}

}  // namespace crownprep::gui::ui

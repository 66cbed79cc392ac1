#include "app/gui/tools/tool_ui.h"

#include <imgui.h>

#include <algorithm>
#include <cmath>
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

void width_beside_label(const char* label) {
    const float text = ImGui::CalcTextSize(label, nullptr, true).x;
    ImGui::SetNextItemWidth(std::max(
        1.0f, ImGui::GetContentRegionAvail().x - text - ImGui::GetStyle().ItemInnerSpacing.x));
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

void color_legend(const char* title, const char* note, float lo, float hi,
                  const std::function<glm::vec3(float)>& color, const char* tick_format, int ticks,
                  int slot) {
    if (!ImGui::GetCurrentContext()) return;
    ImDrawList* dl = ImGui::GetBackgroundDrawList();
    const ImGuiIO& io = ImGui::GetIO();
    const float s = ImGui::GetFontSize() / 17.0f;
    const float x = io.DisplaySize.x - (412.0f + 200.0f + 210.0f * static_cast<float>(slot)) * s;
    const float y0 = 60.0f * s, h = 200.0f * s, w = 18.0f * s;
    auto rgba = [](float r, float g, float b, float a = 1) {
        return ImGui::GetColorU32(ImVec4(r, g, b, a));
    };
    dl->AddRectFilled(ImVec2(x - 10 * s, y0 - 30 * s), ImVec2(x + w + 175 * s, y0 + h + 40 * s),
                      rgba(0.08f, 0.09f, 0.11f, 0.75f), 6.0f);
    dl->AddText(ImVec2(x - 4 * s, y0 - 26 * s), rgba(0.9f, 0.9f, 0.9f), title);
    if (note && *note)
        dl->AddText(ImVec2(x - 4 * s, y0 + h + 18 * s), rgba(0.75f, 0.85f, 0.78f), note);
    const int steps = 64;
    for (int i = 0; i < steps; ++i) {
        const float v = hi + (lo - hi) * (static_cast<float>(i) + 0.5f) / steps;
        const glm::vec3 c = color(v);
        dl->AddRectFilled(ImVec2(x, y0 + h * i / steps),
                          ImVec2(x + w, y0 + h * (i + 1) / steps + 1), rgba(c.r, c.g, c.b));
    }
    for (int k = 0; k < ticks; ++k) {
        const float f = ticks > 1 ? static_cast<float>(k) / static_cast<float>(ticks - 1) : 0.0f;
        const float v = hi + (lo - hi) * f;
        const float y = y0 + h * f;
        char text[40];
        std::snprintf(text, sizeof text, tick_format, v);
        dl->AddLine(ImVec2(x + w, y), ImVec2(x + w + 4, y), rgba(0.9f, 0.9f, 0.9f));
        dl->AddText(ImVec2(x + w + 7 * s, y - 7 * s), rgba(0.9f, 0.9f, 0.9f), text);
    }
}

void colour_map_choice(const char* id, ColourMap& map) {
    int m = static_cast<int>(map);
    ImGui::PushID(id);
    ImGui::TextUnformatted("Colour");
    const char* names[] = {"none", "thickness", "undercut"};
    for (int i = 0; i < 3; ++i) {
        ImGui::SameLine();
        ImGui::RadioButton(names[i], &m, i);
    }
    ImGui::PopID();
    map = static_cast<ColourMap>(m);
}

Eigen::Vector3d across_axis(const Eigen::Vector3d& axis_direction, double angle_rad) {
    const Eigen::Vector3d d = axis_direction.normalized();
    Eigen::Vector3d u = Eigen::Vector3d::UnitX() - d * d.x();
    if (u.norm() < 0.3) u = Eigen::Vector3d::UnitY() - d * d.y();
    u.normalize();
    const Eigen::Vector3d w = d.cross(u);
    return std::cos(angle_rad) * u + std::sin(angle_rad) * w;
}

std::vector<SectionCurve> axis_section(const geo::MeshSlicer& slicer, const geo::Axis& axis,
                                       const Eigen::Vector3d& across, const glm::vec4& color,
                                       float width_px) {
    const Eigen::Vector3d d = axis.direction.normalized();
    const Eigen::Vector3d n = d.cross(across).normalized();
    std::vector<SectionCurve> out;
    for (const auto& line : slicer.slice(n, n.dot(axis.origin))) {
        SectionCurve c;
        c.color = color;
        c.width_px = width_px;
        c.closed = line.closed;
        for (const auto& p : line.points) {
            const Eigen::Vector3d q = p.position - axis.origin;
            c.points.emplace_back(q.dot(across), q.dot(d));
        }
        out.push_back(std::move(c));
    }
    return out;
}

void section_pane(const char* title, const std::vector<SectionCurve>& curves,
                  const std::vector<SectionMark>& marks) {
    if (!ImGui::GetCurrentContext()) return;
    ImDrawList* dl = ImGui::GetBackgroundDrawList();
    const ImGuiIO& io = ImGui::GetIO();
    const float s = ImGui::GetFontSize() / 17.0f;
    const float w = 360.0f * s, h = 300.0f * s;
    const float x0 = 400.0f * s, y0 = io.DisplaySize.y - h - 40.0f * s;
    auto rgba = [](const glm::vec4& c) { return ImGui::GetColorU32(ImVec4(c.r, c.g, c.b, c.a)); };
    dl->AddRectFilled(ImVec2(x0, y0), ImVec2(x0 + w, y0 + h), rgba({0.07f, 0.08f, 0.10f, 0.86f}),
                      6.0f);
    dl->AddText(ImVec2(x0 + 8 * s, y0 + 6 * s), rgba({0.9f, 0.9f, 0.9f, 1.0f}), title);
    Eigen::Vector2d lo(1e30, 1e30), hi(-1e30, -1e30);
    for (const auto& c : curves)
        for (const auto& p : c.points) {
            lo = lo.cwiseMin(p);
            hi = hi.cwiseMax(p);
        }
    if (!(hi.x() >= lo.x())) {
        dl->AddText(ImVec2(x0 + 8 * s, y0 + 30 * s), rgba({0.7f, 0.7f, 0.7f, 1.0f}),
                    "nothing to cut yet");
        return;
    }
    const float pad = 26.0f * s;
    const double scale = std::min((w - 2 * pad) / std::max(hi.x() - lo.x(), 1e-3),
                                  (h - 2 * pad - 14 * s) / std::max(hi.y() - lo.y(), 1e-3));
    const Eigen::Vector2d mid = 0.5 * (lo + hi);
    auto at = [&](const Eigen::Vector2d& p) {
        return ImVec2(static_cast<float>(x0 + w / 2 + (p.x() - mid.x()) * scale),
                      static_cast<float>(y0 + 7 * s + h / 2 - (p.y() - mid.y()) * scale));
    };
    // The axis, dashed.
    for (double v = lo.y() - 0.5; v < hi.y() + 0.5; v += 0.6)
        dl->AddLine(at({0.0, v}), at({0.0, std::min(v + 0.3, hi.y() + 0.5)}),
                    rgba({0.95f, 0.3f, 0.55f, 0.6f}), 1.0f);
    std::vector<ImVec2> pts;
    for (const auto& c : curves) {
        pts.clear();
        for (const auto& p : c.points) pts.push_back(at(p));
        if (pts.size() >= 2)
            dl->AddPolyline(pts.data(), static_cast<int>(pts.size()), rgba(c.color),
                            c.closed ? ImDrawFlags_Closed : ImDrawFlags_None, c.width_px * s);
    }
    for (const auto& m : marks) {
        const ImVec2 p = at(m.at);
        dl->AddCircleFilled(p, 3.5f * s, rgba(m.color));
        if (!m.label.empty())
            dl->AddText(
                ImVec2(m.left ? p.x - 8 * s - ImGui::CalcTextSize(m.label.c_str()).x : p.x + 6 * s,
                       p.y + (m.below ? 4.0f : -7.0f) * s),
                rgba(m.color), m.label.c_str());
    }
    // 1 mm scale bar.
    const float bar = static_cast<float>(scale);
    const ImVec2 b0(x0 + w - pad - bar, y0 + h - 12 * s);
    dl->AddLine(b0, ImVec2(b0.x + bar, b0.y), rgba({0.9f, 0.9f, 0.9f, 1.0f}), 2.0f * s);
    dl->AddText(ImVec2(b0.x, b0.y - 17 * s), rgba({0.9f, 0.9f, 0.9f, 1.0f}), "1 mm");
}

}  // namespace crownprep::gui::ui

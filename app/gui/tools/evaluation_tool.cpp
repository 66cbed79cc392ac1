// The Evaluation tool (stage 10): the preparation measured the paper's way by the independent
// evaluator: the numbers against the design, the paper's sections (and every section around the
// circumference) in the 3-D view and in a section pane with the measured features, the thickness
// and undercut maps; and a study (crownprep study --out DIR) opened and browsed case by case.

#include <imgui.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "app/gui/tools/tool.h"
#include "app/gui/tools/tool_ui.h"
#include "geometry/evaluate/evaluation.h"
#include "render/colormap.h"

namespace crownprep::gui {

namespace {

using app::StageId;

double number(const nlohmann::json& o, const char* k) {
    return o.is_object() && o.contains(k) && o[k].is_number() ? o[k].get<double>() : NAN;
}

class EvaluationTool final : public Tool {
  public:
    const char* key() const override { return "evaluate"; }
    const char* label() const override { return "Evaluate"; }
    const char* help() const override {
        return "Measure the preparation from the two meshes alone: the paper's three sections, the "
               "whole "
               "circumference, the occlusal depth along the axis.";
    }
    std::vector<ToolAction> actions() const override {
        return {{"evaluate", 0, 0, "", "measure the preparation"},
                {"eval-section", 1, 1, "INDEX",
                 "show section INDEX (0-5: the paper's 0, 180, 60, 240, 120, 300 deg)"},
                {"open-study", 1, 1, "DIR", "open a study folder (crownprep study --out DIR)"}};
    }

    geo::Result<void> run_action(ToolContext& ctx, const std::string& name,
                                 const std::vector<std::string>& args) override {
        if (name == "evaluate")
            return ctx.run_stage(StageId::Evaluation, "Evaluate the preparation");
        if (name == "eval-section") {
            char* end = nullptr;
            const long i = std::strtol(args[0].c_str(), &end, 10);
            if (end == args[0].c_str() || i < 0 || i > 5)
                return geo::make_error(geo::ErrorCode::InvalidInput, "eval-section: INDEX 0 to 5");
            section_ = static_cast<int>(i);
            return {};
        }
        if (name == "open-study") return open_study(args[0]);
        return Tool::run_action(ctx, name, args);
    }

    void update(ToolContext& ctx) override {
        ViewObject* o = ctx.state().find(kPreparationObject);
        auto e = ctx.plan().output<app::EvaluationOutput>();
        const bool active = ctx.state().active_tool == key();
        if (!o) return;
        const std::vector<double>* values = nullptr;
        if (active && e && e->evaluation && !ctx.plan().stale(StageId::Evaluation)) {
            const auto& maps = e->evaluation->maps;
            if (map_ == ui::ColourMap::Thickness) values = &maps.reduction_thickness_mm;
            if (map_ == ui::ColourMap::Undercut) values = &maps.undercut_mm;
        }
        if (!values || values->size() != o->num_vertices) {
            if (o->field_key == field_key_) o->field.style = render::FieldStyle::None;
            return;
        }
        const std::uint64_t k = (ctx.plan().slot(StageId::Evaluation).revision << 2 |
                                 static_cast<std::uint64_t>(map_)) |
                                (1ull << 60);
        if (o->field_key != k) {
            std::vector<float> f(values->size());
            for (std::size_t i = 0; i < f.size(); ++i) {
                const double v = (*values)[i];
                const bool changed = e->evaluation->maps.changed.size() == f.size() &&
                                     e->evaluation->maps.changed[i];
                f[i] = std::isfinite(v) && (changed || map_ == ui::ColourMap::Undercut)
                           ? static_cast<float>(v)
                           : render::kFieldNoData;
            }
            o->gpu->set_field(std::move(f));
            o->field_key = field_key_ = k;
        }
        if (map_ == ui::ColourMap::Thickness) {
            o->field.style = render::FieldStyle::Thickness;
            o->field.tolerance_mm = 0.5f;
            o->field.range_mm = 2.5f;
        } else {
            o->field.style = render::FieldStyle::Deviation;
            o->field.tolerance_mm = 0.01f;
            o->field.range_mm = 0.2f;
        }
    }

    void add_to_scene(const ToolContext& ctx, render::RenderScene& scene, float r) const override {
        if (ctx.state().active_tool != key()) return;
        auto e = ctx.plan().output<app::EvaluationOutput>();
        if (!e || !e->evaluation) return;
        const geo::Evaluation& ev = *e->evaluation;
        // The measured features of every valid section; the selected one bright.
        const int selected = selected_section(ev);
        for (int i = 0; i < static_cast<int>(ev.sections.size()); ++i) {
            const geo::ShoulderSection& s = ev.sections[static_cast<std::size_t>(i)];
            if (!s.valid) continue;
            render::Polyline l;
            for (const auto& p : s.profile)
                l.points.push_back(ui::to_glm(s.origin + p.x() * s.u_axis + p.y() * s.v_axis));
            const bool paper = std::find(ev.paper_sections.begin(), ev.paper_sections.end(), i) !=
                               ev.paper_sections.end();
            l.color = i == selected ? glm::vec4(0.2f, 0.85f, 1.0f, 1.0f)
                      : paper       ? glm::vec4(0.3f, 0.6f, 0.95f, 0.8f)
                                    : glm::vec4(0.6f, 0.65f, 0.75f, 0.35f);
            l.width_px = i == selected ? 3.0f : 1.5f;
            l.show_hidden = i == selected;
            scene.polylines.push_back(std::move(l));
        }
        if (selected >= 0) {
            const auto& s = ev.sections[static_cast<std::size_t>(selected)];
            for (const Eigen::Vector2d& p : {s.outer_margin, s.inner_turning, s.occlusal_boundary})
                scene.markers.push_back({ui::to_glm(s.origin + p.x() * s.u_axis + p.y() * s.v_axis),
                                         0.5f * r,
                                         {1.0f, 0.85f, 0.3f},
                                         true});
        }
        render::Polyline axis;
        axis.points = {ui::to_glm(ev.axis.origin - 3.0 * ev.axis.direction),
                       ui::to_glm(ev.axis.origin + 10.0 * ev.axis.direction)};
        axis.color = {0.4f, 0.9f, 0.5f, 0.9f};
        axis.width_px = 2.0f;
        axis.show_hidden = true;
        scene.polylines.push_back(std::move(axis));
    }

    void overlay(ToolContext& ctx) override {
        if (ctx.state().active_tool != key()) return;
        auto e = ctx.plan().output<app::EvaluationOutput>();
        if (!e || !e->evaluation) return;
        const geo::Evaluation& ev = *e->evaluation;
        if (map_ == ui::ColourMap::Thickness)
            ui::color_legend(
                "Reduction", "red: thinner than 0.5 mm", 0.0f, 2.5f,
                [](float t) { return render::thickness_color(t, 2.5f, 0.5f); }, "%.2f mm");
        else if (map_ == ui::ColourMap::Undercut)
            ui::color_legend(
                "Undercut", "green: none (< 0.01 mm)", 0.0f, 0.2f,
                [](float t) { return render::deviation_color(t, 0.2f, 0.01f); }, "%.2f mm");
        const int i = selected_section(ev);
        if (i < 0) return;
        const geo::ShoulderSection& s = ev.sections[static_cast<std::size_t>(i)];
        std::vector<ui::SectionCurve> curves;
        curves.push_back({s.original_profile, {0.7f, 0.7f, 0.74f, 0.9f}, 1.5f, false});
        curves.push_back({s.profile, {0.98f, 0.72f, 0.35f, 1.0f}, 2.5f, false});
        auto fitted = [&](const geo::Line2& l, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
            // The fitted line drawn between two feature points (its measured extent).
            const Eigen::Vector2d d = l.direction.normalized();
            const Eigen::Vector2d pa = l.point + d * d.dot(a - l.point),
                                  pb = l.point + d * d.dot(b - l.point);
            curves.push_back({{pa, pb}, {0.3f, 0.85f, 1.0f, 0.95f}, 1.5f, false});
        };
        if (s.valid) {
            fitted(s.ledge_line, s.outer_margin, s.inner_turning);
            fitted(s.wall_line, s.inner_turning, s.occlusal_boundary);
        }
        std::vector<ui::SectionMark> marks;
        char width[48], angle[48];
        std::snprintf(width, sizeof width, "width %.3f mm", s.shoulder_width_mm);
        std::snprintf(angle, sizeof angle, "wall %.2f deg", s.wall_angle_rad * 180.0 / M_PI);
        marks.push_back({s.outer_margin, {1.0f, 0.85f, 0.3f, 1.0f}, "margin", true, true});
        marks.push_back({s.inner_turning, {1.0f, 0.85f, 0.3f, 1.0f}, width});
        marks.push_back({s.occlusal_boundary, {1.0f, 0.85f, 0.3f, 1.0f}, angle});
        char title[96];
        std::snprintf(title, sizeof title, "Section %.0f deg%s", s.angle_rad * 180.0 / M_PI,
                      s.valid ? "" : " (not measured)");
        ui::section_pane(title, curves, marks);
    }

    void panel(ToolContext& ctx) override {
        ui::hint(help());
        const bool ready = ctx.plan().has(StageId::Preparation);
        if (!ready) ui::hint("Design the preparation first (Design).");
        if (ui::wide_button("Evaluate the preparation",
                            ready && !ctx.stage_running(StageId::Evaluation)))
            (void)run_action(ctx, "evaluate", {});
        ui::stage_line(ctx, StageId::Evaluation);
        auto e = ctx.plan().output<app::EvaluationOutput>();
        if (e) metrics_table(e->metrics);
        if (e && e->evaluation) {
            const geo::Evaluation& ev = *e->evaluation;
            ImGui::Text("Axis from %s, %d passes", geo::to_string(ev.axis_source),
                        ev.axis_iterations);
            ImGui::Text("Removed %.1f mm3 (%.0f %% of the tooth remains)", ev.volume.removed_mm3,
                        100.0 * ev.volume.remaining_fraction);
            ImGui::Text("Margin: %d loop(s), %d of %d sections measured", ev.continuity.outer_loops,
                        ev.continuity.sections_valid, ev.continuity.sections_total);
            if (ev.pulp)
                ImGui::TextColored(ev.pulp->min_distance_mm < 0.5 ? ImVec4(0.95f, 0.4f, 0.3f, 1)
                                                                  : ImVec4(0.4f, 0.85f, 0.5f, 1),
                                   "Pulp %.2f mm away%s", ev.pulp->min_distance_mm,
                                   ev.pulp->exposed ? " (EXPOSED)" : "");
            ImGui::SliderInt("Section", &section_, 0, 5,
                             section_names()[static_cast<std::size_t>(std::clamp(section_, 0, 5))]);
            ui::colour_map_choice("evaluate", map_);
            for (const auto& w : ev.report.warnings) ImGui::TextWrapped("! %s", w.c_str());
        }
        ImGui::Separator();
        ui::heading("Study");
        ImGui::InputText("Folder", study_dir_, sizeof study_dir_);
        if (ImGui::Button("Open study")) {
            if (auto ok = open_study(study_dir_); !ok) ctx.log().error(ok.error().message);
        }
        if (!study_.is_null()) study_browser();
    }

    nlohmann::json state_json(const ToolContext& ctx) const override {
        auto e = ctx.plan().output<app::EvaluationOutput>();
        nlohmann::json j = {
            {"has_evaluation", e != nullptr},
            {"stale", ctx.plan().stale(StageId::Evaluation)},
            {"section", section_},
            {"study_preparations", study_.is_object() && study_.contains("preparations")
                                       ? study_["preparations"].size()
                                       : 0}};
        if (e)
            for (const char* k : {"occlusal_reduction_mm", "shoulder_width_mm", "convergence_deg"})
                if (e->metrics.contains(k))
                    j[k] = {{"mean", e->metrics[k].value("mean", nlohmann::json())},
                            {"error", e->metrics[k].value("error", nlohmann::json())}};
        return j;
    }

  private:
    static const std::array<const char*, 6>& section_names() {
        static const std::array<const char*, 6> n = {"0 deg",   "180 deg", "60 deg",
                                                     "240 deg", "120 deg", "300 deg"};
        return n;
    }

    int selected_section(const geo::Evaluation& ev) const {
        if (section_ < 0 || section_ >= static_cast<int>(ev.paper_sections.size())) return -1;
        const int i = ev.paper_sections[static_cast<std::size_t>(section_)];
        return i >= 0 && i < static_cast<int>(ev.sections.size()) ? i : -1;
    }

    static void metrics_table(const nlohmann::json& m) {
        if (!ImGui::BeginTable("metrics", 4, ImGuiTableFlags_Borders | ImGuiTableFlags_RowBg))
            return;
        for (const char* h : {"", "design", "measured", "max |error|"}) ImGui::TableSetupColumn(h);
        ImGui::TableHeadersRow();
        const char* names[] = {"Occlusal mm", "Shoulder mm", "Convergence deg"};
        const char* keys[] = {"occlusal_reduction_mm", "shoulder_width_mm", "convergence_deg"};
        for (int i = 0; i < 3; ++i) {
            if (!m.contains(keys[i])) continue;
            const auto& p = m[keys[i]];
            ImGui::TableNextRow();
            ImGui::TableNextColumn();
            ImGui::TextUnformatted(names[i]);
            ImGui::TableNextColumn();
            ImGui::Text("%.2f", number(p, "design"));
            ImGui::TableNextColumn();
            ImGui::Text("%.4f", number(p, "mean"));
            if (ImGui::IsItemHovered())
                ImGui::SetTooltip("sd %.4f, min %.4f, max %.4f, %zu values", number(p, "sd"),
                                  number(p, "min"), number(p, "max"),
                                  p.contains("values") ? p["values"].size() : std::size_t{0});
            ImGui::TableNextColumn();
            ImGui::Text("%.4f", p.contains("error") ? number(p["error"], "max") : NAN);
        }
        ImGui::EndTable();
    }

    geo::Result<void> open_study(const std::string& dir) {
        const std::filesystem::path file = std::filesystem::path(dir) / "summary.json";
        std::ifstream in(file);
        if (!in)
            return geo::make_error(
                geo::ErrorCode::Io,
                file.string() + ": cannot be read (run crownprep study --out DIR)");
        auto j = nlohmann::json::parse(in, nullptr, false);
        if (j.is_discarded() || !j.is_object() || !j.contains("preparations"))
            return geo::make_error(geo::ErrorCode::InvalidInput,
                                   file.string() + ": not a study summary");
        study_ = std::move(j);
        return {};
    }

    void study_browser() {
        ImGui::Text("%zu preparations, %d complete cases", study_["preparations"].size(),
                    study_.value("complete_cases", 0));
        if (!ImGui::BeginTable(
                "study", 5,
                ImGuiTableFlags_Borders | ImGuiTableFlags_RowBg | ImGuiTableFlags_ScrollY,
                ImVec2(0, 220)))
            return;
        for (const char* h : {"case", "standard", "occl. mm", "shoulder mm", "conv. deg"})
            ImGui::TableSetupColumn(h);
        ImGui::TableHeadersRow();
        for (const auto& p : study_["preparations"]) {
            ImGui::TableNextRow();
            ImGui::TableNextColumn();
            ImGui::TextUnformatted(p.value("case", "").c_str());
            ImGui::TableNextColumn();
            ImGui::TextUnformatted(p.value("standard", "").c_str());
            for (const char* k :
                 {"occlusal_reduction_mm", "shoulder_width_mm", "convergence_deg"}) {
                ImGui::TableNextColumn();
                if (p.value("ok", false) && p.contains(k))
                    ImGui::Text("%.4f", number(p[k], "mean_abs_error"));
                else
                    ImGui::TextDisabled("failed");
            }
        }
        ImGui::EndTable();
    }

    int section_ = 0;
    ui::ColourMap map_ = ui::ColourMap::None;
    std::uint64_t field_key_ = 0;
    char study_dir_[512] = "";
    nlohmann::json study_;
};

}  // namespace

std::unique_ptr<Tool> make_evaluation_tool() {
    return std::make_unique<EvaluationTool>();
}

}  // namespace crownprep::gui

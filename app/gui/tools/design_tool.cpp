// The Design tool (stage 9): the preparation's parameters as sliders, the prepared tooth redesigned
// while a slider moves, the original translucent around it, a cross-section through the axis, the
// reduction-thickness and undercut maps, the pulp clearance.

#include <imgui.h>

#include <cmath>
#include <map>
#include <memory>

#include "app/gui/tools/tool.h"
#include "app/gui/tools/tool_ui.h"
#include "geometry/evaluate/mesh_slicer.h"
#include "geometry/prep/preparation_designer.h"
#include "render/colormap.h"

namespace crownprep::gui {

namespace {

using app::ParamId;
using app::StageId;

class DesignTool final : public Tool {
  public:
    const char* key() const override { return "design"; }
    const char* label() const override { return "Design"; }
    const char* help() const override {
        return "Move a slider: the preparation follows. The original is shown translucent; the "
               "section pane cuts both through the long axis.";
    }
    std::vector<ToolAction> actions() const override {
        return {{"design", 0, 0, "", "design the preparation now (it also follows every slider)"},
                {"preset", 1, 1, "NAME", "apply a design preset (paper-a, paper-b, zirconia, ...)"},
                {"design-map", 1, 1, "none|thickness|undercut", "colour the preparation"},
                {"section-angle", 1, 1, "DEG", "turn the section plane about the axis"}};
    }

    geo::Result<void> run_action(ToolContext& ctx, const std::string& name,
                                 const std::vector<std::string>& args) override {
        if (name == "design") return ctx.run_stage(StageId::Preparation, "Design the preparation");
        if (name == "preset") return apply(ctx, args[0]);
        if (name == "design-map") {
            if (args[0] == "none")
                map_ = ui::ColourMap::None;
            else if (args[0] == "thickness")
                map_ = ui::ColourMap::Thickness;
            else if (args[0] == "undercut")
                map_ = ui::ColourMap::Undercut;
            else
                return geo::make_error(geo::ErrorCode::InvalidInput,
                                       "design-map: none, thickness or undercut");
            return {};
        }
        if (name == "section-angle") {
            char* end = nullptr;
            const double a = std::strtod(args[0].c_str(), &end);
            if (end == args[0].c_str() || !std::isfinite(a))
                return geo::make_error(geo::ErrorCode::InvalidInput,
                                       "section-angle: a number of degrees");
            section_deg_ = static_cast<float>(std::fmod(a, 360.0));
            return {};
        }
        return Tool::run_action(ctx, name, args);
    }

    void activate(ToolContext& ctx) override {
        for (const char* hide : {kScanCrownObject, kClinicalCrownObject, kRootObject, kScanObject})
            if (ViewObject* o = ctx.state().find(hide)) o->visible = false;
        if (ViewObject* o = ctx.state().find(kPreparationObject)) o->visible = true;
    }

    void update(ToolContext& ctx) override {
        const bool active = ctx.state().active_tool == key();
        // The original, translucent around the preparation while designing.
        if (ViewObject* f = ctx.state().find(kFusedObject)) {
            // The Evaluate tool measures the same preparation: it sees it through the original too.
            const bool shows_preparation = active || ctx.state().active_tool == "evaluate";
            const bool see_through =
                shows_preparation && ghost_ && ctx.plan().has(StageId::Preparation);
            f->material.opacity = see_through ? 0.22f : 1.0f;
            if (see_through) f->visible = true;
        }
        ViewObject* o = ctx.state().find(kPreparationObject);
        auto prep = ctx.plan().output<app::PreparationOutput>();
        if (!o || !prep) return;
        const bool wanted =
            active && map_ != ui::ColourMap::None &&
            (map_ == ui::ColourMap::Thickness ? prep->thickness_mm : prep->undercut).size() ==
                o->num_vertices;
        if (!wanted) {
            if (o->field_key == field_key_) o->field.style = render::FieldStyle::None;
            return;
        }
        const std::uint64_t k = (ctx.plan().slot(StageId::Preparation).revision << 2 |
                                 static_cast<std::uint64_t>(map_)) |
                                (1ull << 61);
        if (o->field_key != k) {
            o->gpu->set_field(map_ == ui::ColourMap::Thickness ? prep->thickness_mm
                                                               : prep->undercut);
            o->field_key = field_key_ = k;
        }
        if (map_ == ui::ColourMap::Thickness) {
            o->field.style = render::FieldStyle::Thickness;
            o->field.tolerance_mm = kMinThicknessMm;
            o->field.range_mm = kThicknessRangeMm;
        } else {
            o->field.style = render::FieldStyle::Deviation;
            o->field.tolerance_mm = 0.5f;  // 0 (no undercut) green, 1 red
            o->field.range_mm = 1.0f;
        }
    }

    void add_to_scene(const ToolContext& ctx, render::RenderScene& scene, float) const override {
        if (ctx.state().active_tool != key()) return;
        auto prep = ctx.plan().output<app::PreparationOutput>();
        auto axis = ctx.plan().output<app::AxisOutput>();
        if (!prep || !prep->design || !axis) return;
        const glm::vec4 line_color = ctx.plan().stale(StageId::Preparation)
                                         ? glm::vec4(0.95f, 0.6f, 0.4f, 0.8f)
                                         : glm::vec4(0.2f, 0.75f, 0.95f, 1.0f);
        for (const auto* loop :
             {&prep->design->inner_shoulder_loop, &prep->design->occlusal_boundary_loop}) {
            render::Polyline l;
            for (const auto& p : *loop) l.points.push_back(ui::to_glm(p));
            l.closed = true;
            l.color = line_color;
            l.width_px = 2.0f;
            l.show_hidden = true;
            scene.polylines.push_back(std::move(l));
        }
        // Where the section pane cuts: a line across the axis at the margin's height.
        const Eigen::Vector3d r =
            ui::across_axis(axis->axis.direction, section_deg_ * M_PI / 180.0);
        const Eigen::Vector3d o = axis->axis.origin;
        render::Polyline cut;
        cut.points = {ui::to_glm(o - 7.0 * r), ui::to_glm(o + 7.0 * r)};
        cut.color = {0.95f, 0.95f, 0.95f, 0.6f};
        cut.width_px = 1.5f;
        cut.show_hidden = true;
        scene.polylines.push_back(std::move(cut));
    }

    void overlay(ToolContext& ctx) override {
        if (ctx.state().active_tool != key()) return;
        auto prep = ctx.plan().output<app::PreparationOutput>();
        auto fused = ctx.plan().output<app::FusionOutput>();
        auto axis = ctx.plan().output<app::AxisOutput>();
        if (map_ == ui::ColourMap::Thickness && prep && !prep->thickness_mm.empty())
            ui::color_legend(
                "Reduction", "red: thinner than 0.5 mm", 0.0f, kThicknessRangeMm,
                [](float t) {
                    return render::thickness_color(t, kThicknessRangeMm, kMinThicknessMm);
                },
                "%.2f mm");
        else if (map_ == ui::ColourMap::Undercut && prep && !prep->undercut.empty())
            ui::color_legend(
                "Undercut", "red: hidden from the insertion axis", 0.0f, 1.0f,
                [](float t) { return render::deviation_color(t, 1.0f, 0.5f); }, "%.0f", 2);
        if (!show_section_ || !fused || !axis) return;
        std::vector<ui::SectionCurve> curves;
        const Eigen::Vector3d r =
            ui::across_axis(axis->axis.direction, section_deg_ * M_PI / 180.0);
        for (auto& c : ui::axis_section(slicer(fused->tooth), axis->axis, r,
                                        {0.75f, 0.75f, 0.78f, 0.9f}, 1.5f))
            curves.push_back(std::move(c));
        if (prep)
            for (auto& c : ui::axis_section(slicer(prep->tooth), axis->axis, r,
                                            {0.98f, 0.72f, 0.35f, 1.0f}, 2.5f))
                curves.push_back(std::move(c));
        char title[96];
        std::snprintf(title, sizeof title, "Section through the axis, %.0f deg (grey original)",
                      section_deg_);
        ui::section_pane(title, curves, {});
    }

    void panel(ToolContext& ctx) override {
        ui::hint(help());
        const auto& presets = app::presets(app::PresetKind::Design);
        ui::width_beside_label("Preset");
        if (ImGui::BeginCombo("Preset", preset_label_.c_str())) {
            for (const auto& p : presets)
                if (ImGui::Selectable(p.label.c_str())) (void)apply(ctx, p.key);
            ImGui::EndCombo();
        }
        if (ImGui::IsItemHovered() && !preset_source_.empty())
            ImGui::SetTooltip("%s", preset_source_.c_str());
        for (ParamId id : {ParamId::OcclusalReductionMm, ParamId::ShoulderWidthMm,
                           ParamId::ConvergenceDeg, ParamId::MarginType})
            ui::parameter_slider(ctx, id);
        if (ctx.plan().doc().parameters.margin_type() == app::MarginType::RoundedShoulder)
            ui::parameter_slider(ctx, ParamId::ShoulderRadiusMm);
        if (ImGui::TreeNode("More")) {
            for (ParamId id :
                 {ParamId::LineAngleRadiusMm, ParamId::MarginHeightMm, ParamId::FissureSmoothingMm})
                ui::parameter_slider(ctx, id);
            ImGui::TreePop();
        }
        const bool ready = ctx.plan().has(StageId::Axis) && ctx.plan().has(StageId::Margin);
        if (!ready) ui::hint("Needs the margin and the long axis (Margin, Axis).");
        if (ui::wide_button("Design now", ready && !ctx.stage_running(StageId::Preparation)))
            (void)run_action(ctx, "design", {});
        ui::stage_line(ctx, StageId::Preparation);

        ImGui::Separator();
        ImGui::Checkbox("Original translucent", &ghost_);
        ImGui::SameLine();
        ImGui::Checkbox("Section", &show_section_);
        if (show_section_) {
            ui::width_beside_label("Section angle");
            ImGui::SliderFloat("Section angle", &section_deg_, 0.0f, 360.0f, "%.0f deg");
        }
        ui::colour_map_choice("design", map_);

        auto prep = ctx.plan().output<app::PreparationOutput>();
        if (!prep) return;
        ImGui::Separator();
        if (prep->design) {
            const auto& f = prep->design->figures;
            ImGui::Text(
                "Removed %.1f mm3 of %.1f (%.0f %%)", f.removed_volume_mm3, f.original_volume_mm3,
                f.original_volume_mm3 > 0 ? 100.0 * f.removed_volume_mm3 / f.original_volume_mm3
                                          : 0.0);
            ImGui::Text("Abutment height %.2f - %.2f mm", f.min_abutment_height_mm,
                        f.max_abutment_height_mm);
            if (f.min_abutment_height_mm < 3.0)
                ImGui::TextColored(ImVec4(0.95f, 0.7f, 0.3f, 1),
                                   "Short abutment (< 3 mm): retention is at risk");
        }
        if (!prep->thickness_mm.empty()) {
            ImGui::Text("Thinnest reduction %.2f mm", prep->min_thickness_mm);
            if (prep->undercut_area_mm2 > 0.01)
                ImGui::TextColored(ImVec4(0.95f, 0.4f, 0.3f, 1),
                                   "Undercut %.2f mm2 against the insertion axis",
                                   prep->undercut_area_mm2);
            else
                ImGui::TextColored(ImVec4(0.4f, 0.85f, 0.5f, 1),
                                   "No undercut against the insertion axis");
        }
        if (prep->design && prep->design->pulp) {
            const auto& p = *prep->design->pulp;
            const ImVec4 c = p.min_thickness_mm < p.warning_threshold_mm
                                 ? ImVec4(0.95f, 0.4f, 0.3f, 1)
                                 : ImVec4(0.4f, 0.85f, 0.5f, 1);
            // Wrapped: the place ("at azimuth 133° …") runs past the panel's width.
            ImGui::PushStyleColor(ImGuiCol_Text, c);
            ImGui::TextWrapped("Dentine over the pulp %.2f mm (%s)", p.min_thickness_mm,
                               p.place.c_str());
            ImGui::PopStyleColor();
        }
        if (prep->design)
            for (const auto& w : prep->design->report.warnings)
                ImGui::TextWrapped("! %s", w.c_str());
    }

    nlohmann::json state_json(const ToolContext& ctx) const override {
        auto prep = ctx.plan().output<app::PreparationOutput>();
        nlohmann::json j = {{"object", kPreparationObject},
                            {"has_preparation", prep != nullptr},
                            {"stale", ctx.plan().stale(StageId::Preparation)},
                            {"map", map_ == ui::ColourMap::None        ? "none"
                                    : map_ == ui::ColourMap::Thickness ? "thickness"
                                                                       : "undercut"},
                            {"section_deg", section_deg_},
                            {"preset", preset_key_}};
        if (prep) {
            j["triangles"] = prep->tooth->n_faces();
            j["min_thickness_mm"] = prep->min_thickness_mm;
            j["undercut_area_mm2"] = prep->undercut_area_mm2;
            if (prep->design) j["removed_mm3"] = prep->design->figures.removed_volume_mm3;
            if (prep->design && prep->design->pulp)
                j["pulp_dentine_mm"] = prep->design->pulp->min_thickness_mm;
        }
        if (const ViewObject* f = ctx.state().find(kFusedObject))
            j["original_opacity"] = f->material.opacity;
        return j;
    }

  private:
    static constexpr float kMinThicknessMm = 0.5f, kThicknessRangeMm = 2.5f;

    geo::Result<void> apply(ToolContext& ctx, const std::string& key) {
        const app::ParameterPreset* p = app::find_preset(app::PresetKind::Design, key);
        if (!p)
            return geo::make_error(geo::ErrorCode::InvalidInput,
                                   "preset: unknown design preset '" + key + "'");
        app::ParameterValues next = ctx.plan().doc().parameters;
        if (auto ok = app::apply_preset(*p, next); !ok) return ok;
        ctx.edit("preset " + p->label, [next](app::Case& c) { c.parameters = next; });
        preset_key_ = p->key;
        preset_label_ = p->label;
        preset_source_ = p->source;
        return {};
    }

    /// One slicer per mesh shown (the original, the latest design), rebuilt when it changes.
    const geo::MeshSlicer& slicer(const app::MeshPtr& mesh) {
        auto it = slicers_.find(mesh.get());
        if (it == slicers_.end() || it->second.first != mesh) {
            if (slicers_.size() > 4) slicers_.clear();
            it = slicers_
                     .insert_or_assign(mesh.get(),
                                       std::pair{mesh, std::make_shared<geo::MeshSlicer>(*mesh)})
                     .first;
        }
        return *it->second.second;
    }

    ui::ColourMap map_ = ui::ColourMap::None;
    bool ghost_ = true, show_section_ = true;
    float section_deg_ = 0.0f;
    std::string preset_key_, preset_label_ = "(choose)", preset_source_;
    std::uint64_t field_key_ = 0;
    std::map<const geo::TriMesh*, std::pair<app::MeshPtr, std::shared_ptr<geo::MeshSlicer>>>
        slicers_;
};

}  // namespace

std::unique_ptr<Tool> make_design_tool() {
    return std::make_unique<DesignTool>();
}

}  // namespace crownprep::gui

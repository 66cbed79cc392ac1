// The Margin tool (stage 4): click along the gingival margin on the scan; the heuristic search
// joins the picks along the crease, live under the cursor; drag a pick to move it, right-click to
// delete it, a click near the loop inserts one there; propose the whole margin from curvature;
// cut the scan along it.

#include <imgui.h>

#include <chrono>
#include <cstdio>

#include "app/case/stage_runs.h"
#include "app/gui/tools/tool.h"
#include "app/gui/tools/tool_ui.h"
#include "geometry/margin/margin_tracer.h"

namespace crownprep::gui {

namespace {

using app::ScanPoint;
using app::StageId;

std::vector<Eigen::Vector3d> positions(const std::vector<ScanPoint>& pts) {
    std::vector<Eigen::Vector3d> out;
    for (const auto& p : pts) out.push_back(p.mm);
    return out;
}

/// Where a new pick at `p` goes: between the two picks whose path it lengthens least.
std::size_t insert_index(const std::vector<ScanPoint>& picks, const Eigen::Vector3d& p) {
    if (picks.size() < 3) return picks.size();
    std::size_t best = picks.size();
    double best_cost = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < picks.size(); ++i) {
        const auto& a = picks[i].mm;
        const auto& b = picks[(i + 1) % picks.size()].mm;
        const double cost = (a - p).norm() + (p - b).norm() - (a - b).norm();
        if (cost < best_cost) {
            best_cost = cost;
            best = i + 1;
        }
    }
    return best;
}

class MarginTool final : public Tool {
  public:
    const char* key() const override { return "margin"; }
    const char* label() const override { return "Margin"; }
    const char* help() const override {
        return "Click along the gingival margin on the scan; drag a point to move it, right-click "
               "to delete it.";
    }
    std::vector<ToolAction> actions() const override {
        return {{"propose-margin", 0, 0, "", "propose the whole margin from curvature"},
                {"cut", 0, 0, "", "cut the scan along the margin: scan crown + gingiva"},
                {"clear-margin", 0, 0, "", "remove every margin point"}};
    }

    geo::Result<void> run_action(ToolContext& ctx, const std::string& name,
                                 const std::vector<std::string>& args) override {
        if (name == "propose-margin") return propose(ctx);
        if (name == "cut") return ctx.run_stage(StageId::ScanCrown, "Cutting the scan along the margin");
        if (name == "clear-margin") {
            ctx.edit("clear the margin", [](app::Case& c) { c.picks.margin.clear(); });
            return {};
        }
        return Tool::run_action(ctx, name, args);
    }

    bool click(ToolContext& ctx, const std::optional<Pick>& pick, int button) override {
        const auto& picks = ctx.plan().doc().picks.margin;
        if (button == 1) {
            if (hovered_ < 0 || hovered_ >= static_cast<int>(picks.size())) return false;
            const int i = hovered_;
            ctx.edit("delete margin point " + std::to_string(i + 1),
                     [i](app::Case& c) { c.picks.margin.erase(c.picks.margin.begin() + i); });
            hovered_ = -1;
            return true;
        }
        if (!pick || pick->object != kScanObject) return false;
        const Eigen::Vector3d p = pick->scan();
        const std::size_t at = insert_index(picks, p);
        ctx.edit("add margin point " + std::to_string(at + 1), [&](app::Case& c) {
            c.picks.margin.insert(c.picks.margin.begin() + static_cast<std::ptrdiff_t>(at), ScanPoint{p});
        });
        preview_.clear();
        return true;
    }

    bool hover(ToolContext& ctx, const HoverEvent& e) override {
        const auto& picks = ctx.plan().doc().picks.margin;
        if (dragging_ >= 0) {
            if (!e.left_down || dragging_ >= static_cast<int>(picks.size())) {
                dragging_ = -1;
                ctx.end_edit();
                return false;
            }
            if (e.pick && e.pick->object == kScanObject) {
                const int i = dragging_;
                const Eigen::Vector3d p = e.pick->scan();
                ctx.change([&](app::Case& c) { c.picks.margin[static_cast<std::size_t>(i)] = ScanPoint{p}; });
            }
            return true;
        }
        hovered_ = ctx.screen_of ? ui::nearest_on_screen(positions(picks), e.cursor, ctx.screen_of) : -1;
        if (e.left_pressed && hovered_ >= 0) {
            dragging_ = hovered_;
            ctx.begin_edit("move margin point " + std::to_string(dragging_ + 1));
            preview_.clear();
            return true;
        }
        if (live_preview_ && hovered_ < 0 && e.pick && e.pick->object == kScanObject)
            update_preview(ctx, e.pick->scan());
        else
            preview_.clear();
        return false;
    }

    void add_to_scene(const ToolContext& ctx, render::RenderScene& scene, float r) const override {
        const bool active = ctx.state().active_tool == key();
        const auto& picks = ctx.plan().doc().picks.margin;
        if (active)
            for (std::size_t i = 0; i < picks.size(); ++i) {
                const bool hot = static_cast<int>(i) == hovered_ || static_cast<int>(i) == dragging_;
                scene.markers.push_back({ui::to_glm(picks[i].mm), 0.8f * r,
                                         hot ? glm::vec3(1.0f) : glm::vec3(0.98f, 0.55f, 0.15f), true});
            }
        if (auto m = ctx.plan().output<app::MarginOutput>(); m && m->loop.size() >= 2) {
            render::Polyline line;
            for (const auto& p : m->loop) line.points.push_back(ui::to_glm(p));
            line.closed = true;
            const bool current = !ctx.plan().stale(StageId::Margin);
            line.color = current ? glm::vec4(1.0f, 0.80f, 0.20f, 1.0f) : glm::vec4(1.0f, 0.45f, 0.3f, 0.8f);
            line.width_px = 3.0f;
            line.show_hidden = true;
            scene.polylines.push_back(std::move(line));
        }
        if (active && preview_.size() >= 2) {
            render::Polyline line;
            for (const auto& p : preview_) line.points.push_back(ui::to_glm(p));
            line.color = {0.55f, 0.95f, 1.0f, 0.9f};
            line.width_px = 2.0f;
            line.show_hidden = true;
            scene.polylines.push_back(std::move(line));
        }
    }

    void overlay(ToolContext& ctx) override {
        ui::point_labels(ctx, positions(ctx.plan().doc().picks.margin), {1.0f, 0.75f, 0.45f});
    }

    void panel(ToolContext& ctx) override {
        auto scan = ctx.plan().output<app::ScanOutput>();
        if (!scan || !scan->tracer) {
            ui::hint(ctx.state().jobs.running(StageId::Scan) ? "Preparing the margin search on the scan..."
                                                            : "Open a case with a scan first.");
            return;
        }
        ui::hint("Click along the gingival margin; the path follows the crease. Drag a point to move "
                 "it, right-click to delete it; a click near the line inserts a point there.");
        ImGui::Checkbox("Live path under the cursor", &live_preview_);
        const auto& picks = ctx.plan().doc().picks.margin;
        ImGui::Text("%zu points", picks.size());
        if (auto m = ctx.plan().output<app::MarginOutput>()) {
            ImGui::SameLine();
            ImGui::Text("  loop %.2f mm, traced in %.2f ms", m->length_mm,
                        1000.0 * ctx.plan().slot(StageId::Margin).seconds);
        }
        ui::stage_line(ctx, StageId::Margin);
        if (ImGui::Button("Propose from curvature")) (void)propose(ctx);
        ImGui::SameLine();
        if (ImGui::Button("Clear")) (void)run_action(ctx, "clear-margin", {});
        const bool can_cut = ctx.plan().has(StageId::Margin) && !ctx.plan().stale(StageId::Margin) &&
                             !ctx.stage_running(StageId::ScanCrown);
        if (ui::wide_button("Cut along the margin", can_cut)) (void)run_action(ctx, "cut", {});
        ui::stage_line(ctx, StageId::ScanCrown);
    }

    nlohmann::json state_json(const ToolContext& ctx) const override {
        using nlohmann::json;
        const auto& plan = ctx.plan();
        json picks = json::array(), px = json::array(), loop = json::array();
        for (const auto& p : plan.doc().picks.margin) {
            picks.push_back({p.mm.x(), p.mm.y(), p.mm.z()});
            if (ctx.screen_of) {
                const glm::dvec2 s = ctx.screen_of(p.mm);
                px.push_back({s.x, s.y});
            }
        }
        auto m = plan.output<app::MarginOutput>();
        if (m)
            for (const auto& p : m->loop) loop.push_back({p.x(), p.y(), p.z()});
        auto scan = plan.output<app::ScanOutput>();
        const std::string& err = ctx.state().stage_error[app::index(StageId::Margin)];
        return {{"object", kScanObject},
                {"ready", scan && scan->tracer},
                {"picks", picks},
                {"picks_px", px},
                {"loop", loop},
                {"length_mm", m ? m->length_mm : 0.0},
                {"update_ms", 1000.0 * plan.slot(StageId::Margin).seconds},
                {"error", plan.stale(StageId::Margin) ? err : std::string()},
                {"stale", plan.stale(StageId::Margin)},
                {"preview_points", preview_.size()}};
    }

  private:
    geo::Result<void> propose(ToolContext& ctx) {
        auto scan = ctx.plan().output<app::ScanOutput>();
        if (!scan) return geo::make_error(geo::ErrorCode::NotFound, "Margin: the scan is not loaded yet");
        // Around the crown under the axis origin pick, else the scan's highest point region.
        Eigen::Vector3d hint;
        if (const auto& o = ctx.plan().doc().picks.axis_origin) {
            hint = o->mm;
        } else {
            const Eigen::Vector3d up = ctx.plan().occlusal();
            double best = -1e300;
            for (auto v : scan->mesh->vertices()) {
                const Eigen::Vector3d p = geo::to_eigen(scan->mesh->point(v));
                if (p.dot(up) > best) {
                    best = p.dot(up);
                    hint = p;
                }
            }
        }
        auto picks = app::propose_margin_picks(*scan, hint);
        if (!picks) {
            ctx.log().warn("margin proposal: " + picks.error().message);
            return picks.error();
        }
        ctx.edit("propose the margin", [&](app::Case& c) { c.picks.margin = *picks; });
        ctx.log().info("proposed a margin from curvature (" + std::to_string(picks->size()) +
                       " points): check and edit it");
        return {};
    }

    void update_preview(ToolContext& ctx, const Eigen::Vector3d& p) {
        auto scan = ctx.plan().output<app::ScanOutput>();
        const auto& picks = ctx.plan().doc().picks.margin;
        if (!scan || !scan->tracer || picks.empty()) {
            preview_.clear();
            return;
        }
        auto v = scan->tracer->nearest_vertex(p);
        if (!v) {
            preview_.clear();
            return;
        }
        if (*v == preview_vertex_) return;
        preview_vertex_ = *v;
        const std::size_t at = insert_index(picks, p);
        const Eigen::Vector3d& before = picks[(at + picks.size() - 1) % picks.size()].mm;
        preview_.clear();
        if (auto a = scan->tracer->path(before, p)) preview_ = *a;
        if (picks.size() >= 3) {
            const Eigen::Vector3d& after = picks[at % picks.size()].mm;
            if (auto b = scan->tracer->path(p, after)) preview_.insert(preview_.end(), b->begin(), b->end());
        }
    }

    bool live_preview_ = true;
    int hovered_ = -1, dragging_ = -1, preview_vertex_ = -1;
    std::vector<Eigen::Vector3d> preview_;
};

}  // namespace

std::unique_ptr<Tool> make_margin_tool() { return std::make_unique<MarginTool>(); }

}  // namespace crownprep::gui

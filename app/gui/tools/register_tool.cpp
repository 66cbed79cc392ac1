// The Register tool (stages 5 and 6): matching points on the CT tooth (blue, stored in the CT
// frame) and on the scan (orange, scan frame); align + ICP, replayed as an animation; the CT
// tooth's signed distance to the scan as a colour map; fusion of the CT tooth with the scan crown.

#include <imgui.h>

#include <cmath>
#include <cstdio>

#include "app/gui/plan_view.h"
#include "app/gui/tools/tool.h"
#include "app/gui/tools/tool_ui.h"
#include "geometry/measure/signed_distance.h"
#include "render/colormap.h"

namespace crownprep::gui {

namespace {

using app::CtPoint;
using app::ScanPoint;
using app::StageId;

constexpr double kReplayStepS = 0.12;  ///< seconds per ICP iterate in the replay

struct Handle {
    enum Set { None, Ct, Scan } set = None;
    int index = -1;
    bool valid() const { return set != None && index >= 0; }
    bool operator==(const Handle&) const = default;
};

/// The colour map state of one object: which inputs it was computed from.
struct DeviationKey {
    const geo::TriMesh* mesh = nullptr;
    const geo::TriMesh* target = nullptr;
    Eigen::Matrix4d placement = Eigen::Matrix4d::Zero();
    bool operator==(const DeviationKey& o) const {
        return mesh == o.mesh && target == o.target && placement == o.placement;
    }
};

struct DeviationStats {
    std::string object;
    double mean_mm = 0, max_mm = 0;
    std::size_t vertices = 0;
};

class RegisterTool final : public Tool {
  public:
    const char* key() const override { return "register"; }
    const char* label() const override { return "Register"; }
    const char* help() const override {
        return "Click matching points on the CT tooth (blue) and on the scan (orange), in the same "
               "order; drag to move, right-click to delete.";
    }
    std::vector<ToolAction> actions() const override {
        return {{"register", 0, 0, "", "landmark alignment of the pairs, then ICP (animated)"},
                {"replay-icp", 0, 0, "", "play the ICP iterations again"},
                {"fuse", 0, 0, "", "fuse the registered CT tooth with the scan crown"},
                {"clear-registration", 0, 0, "", "remove every registration point"},
                {"deviation", 0, 2, "[RANGE_MM [TOLERANCE_MM]]", "colour map range and tolerance"}};
    }

    geo::Result<void> run_action(ToolContext& ctx, const std::string& name,
                                 const std::vector<std::string>& args) override {
        if (name == "register") return ctx.run_stage(StageId::Registration, "Registering CT to scan");
        if (name == "fuse") return ctx.run_stage(StageId::Fusion, "Fusing CT and scan");
        if (name == "replay-icp") {
            start_replay(ctx);
            return {};
        }
        if (name == "clear-registration") {
            ctx.edit("clear the registration points", [](app::Case& c) {
                c.picks.registration_ct.clear();
                c.picks.registration_scan.clear();
            });
            return {};
        }
        if (name == "deviation") {
            if (args.size() >= 1) range_mm_ = static_cast<float>(std::atof(args[0].c_str()));
            if (args.size() >= 2) tolerance_mm_ = static_cast<float>(std::atof(args[1].c_str()));
            if (!(range_mm_ > 0)) range_mm_ = 0.25f;
            if (!(tolerance_mm_ >= 0)) tolerance_mm_ = 0.03f;
            return {};
        }
        return Tool::run_action(ctx, name, args);
    }

    void on_stored(ToolContext& ctx, StageId s) override {
        if (s == StageId::Registration) start_replay(ctx);
    }

    bool click(ToolContext& ctx, const std::optional<Pick>& pick, int button) override {
        if (button == 1) {
            if (!hovered_.valid()) return false;
            const Handle h = hovered_;
            ctx.edit(std::string("delete ") + (h.set == Handle::Ct ? "CT" : "scan") + " point " +
                         std::to_string(h.index + 1),
                     [h](app::Case& c) {
                         if (h.set == Handle::Ct) c.picks.registration_ct.erase(c.picks.registration_ct.begin() + h.index);
                         else c.picks.registration_scan.erase(c.picks.registration_scan.begin() + h.index);
                     });
            hovered_ = {};
            return true;
        }
        if (!pick) return false;
        if (pick->object == kCtToothObject) {
            // The CT side lives in the CT frame: the hit in the CT tooth's own coordinates.
            const CtPoint p{pick->object_frame()};
            ctx.edit("add CT point " + std::to_string(ctx.plan().doc().picks.registration_ct.size() + 1),
                     [p](app::Case& c) { c.picks.registration_ct.push_back(p); });
            return true;
        }
        const ViewObject* o = ctx.state().find(pick->object);
        if (!o || !o->stage || (*o->stage != StageId::Scan && *o->stage != StageId::ScanCrown)) return false;
        const ScanPoint p{pick->scan()};
        ctx.edit("add scan point " + std::to_string(ctx.plan().doc().picks.registration_scan.size() + 1),
                 [p](app::Case& c) { c.picks.registration_scan.push_back(p); });
        return true;
    }

    bool hover(ToolContext& ctx, const HoverEvent& e) override {
        const auto& pk = ctx.plan().doc().picks;
        if (dragging_.valid()) {
            if (!e.left_down) {
                dragging_ = {};
                ctx.end_edit();
                return false;
            }
            if (e.pick) {
                const int i = dragging_.index;
                if (dragging_.set == Handle::Ct && e.pick->object == kCtToothObject &&
                    i < static_cast<int>(pk.registration_ct.size())) {
                    const CtPoint p{e.pick->object_frame()};
                    ctx.change([&](app::Case& c) { c.picks.registration_ct[static_cast<std::size_t>(i)] = p; });
                } else if (dragging_.set == Handle::Scan && e.pick->object != kCtToothObject &&
                           i < static_cast<int>(pk.registration_scan.size())) {
                    const ScanPoint p{e.pick->scan()};
                    ctx.change([&](app::Case& c) { c.picks.registration_scan[static_cast<std::size_t>(i)] = p; });
                }
            }
            return true;
        }
        hovered_ = {};
        if (ctx.screen_of) {
            const int c = ui::nearest_on_screen(ct_world(ctx), e.cursor, ctx.screen_of);
            const int s = ui::nearest_on_screen(scan_world(ctx), e.cursor, ctx.screen_of);
            if (c >= 0) hovered_ = {Handle::Ct, c};
            else if (s >= 0) hovered_ = {Handle::Scan, s};
        }
        if (e.left_pressed && hovered_.valid()) {
            dragging_ = hovered_;
            ctx.begin_edit(std::string("move ") + (dragging_.set == Handle::Ct ? "CT" : "scan") + " point " +
                           std::to_string(dragging_.index + 1));
            return true;
        }
        return false;
    }

    void update(ToolContext& ctx) override {
        AppState& st = ctx.state();
        auto reg = ctx.plan().output<app::RegistrationOutput>();
        if (st.playback.owned_by(key()) && reg && !reg->history.empty()) {
            const int n = static_cast<int>(reg->history.size());
            st.ct_placement_override = reg->history[static_cast<std::size_t>(st.playback.frame(n))];
            if (st.playback.finished()) {
                st.playback.stop();
                st.ct_placement_override.reset();
                // The map lies on the CT tooth where it meets the scan: ghost the scan over it.
                if (show_deviation_)
                    for (const char* name : {kScanCrownObject, kScanObject})
                        if (ViewObject* o = st.find(name); o && o->visible && o->material.opacity > 0.35f)
                            o->material.opacity = 0.3f;
            }
        } else if (!st.playback.owned_by(key())) {
            st.ct_placement_override.reset();
        }
        refresh_deviation(ctx);
    }

    bool busy(const ToolContext& ctx) const override { return ctx.state().playback.owned_by(key()); }

    void add_to_scene(const ToolContext& ctx, render::RenderScene& scene, float r) const override {
        if (ctx.state().active_tool != key()) return;
        const auto cw = ct_world(ctx), sw = scan_world(ctx);
        auto colour = [&](Handle h, glm::vec3 base) {
            return h == hovered_ || h == dragging_ ? glm::vec3(1.0f) : base;
        };
        for (std::size_t i = 0; i < cw.size(); ++i)
            scene.markers.push_back({ui::to_glm(cw[i]), 0.8f * r,
                                     colour({Handle::Ct, int(i)}, {0.20f, 0.55f, 1.0f}), false});
        for (std::size_t i = 0; i < sw.size(); ++i)
            scene.markers.push_back({ui::to_glm(sw[i]), 0.8f * r,
                                     colour({Handle::Scan, int(i)}, {1.0f, 0.55f, 0.15f}), false});
    }

    void overlay(ToolContext& ctx) override {
        if (ctx.state().active_tool == key()) {
            ui::point_labels(ctx, ct_world(ctx), {0.5f, 0.75f, 1.0f});
            ui::point_labels(ctx, scan_world(ctx), {1.0f, 0.72f, 0.4f});
        }
        draw_legend(ctx);
    }

    void panel(ToolContext& ctx) override {
        const auto& pk = ctx.plan().doc().picks;
        ui::hint("Click matching points: on the CT tooth (blue) and on the scan (orange), in the same "
                 "order. Drag a point to move it, right-click to delete it.");
        const std::size_t n = std::max(pk.registration_ct.size(), pk.registration_scan.size());
        if (ImGui::BeginTable("pairs", 3, ImGuiTableFlags_SizingStretchProp | ImGuiTableFlags_RowBg)) {
            ImGui::TableSetupColumn("#", ImGuiTableColumnFlags_WidthFixed);
            ImGui::TableSetupColumn("CT tooth");
            ImGui::TableSetupColumn("scan");
            ImGui::TableHeadersRow();
            for (std::size_t i = 0; i < n; ++i) {
                ImGui::TableNextRow();
                ImGui::TableNextColumn();
                ImGui::Text("%zu", i + 1);
                ImGui::TableNextColumn();
                if (i < pk.registration_ct.size()) {
                    const auto& p = pk.registration_ct[i].mm;
                    ImGui::TextColored(ImVec4(0.45f, 0.7f, 1.0f, 1), "%.1f %.1f %.1f", p.x(), p.y(), p.z());
                } else {
                    ImGui::TextDisabled("pick on CT");
                }
                ImGui::TableNextColumn();
                if (i < pk.registration_scan.size()) {
                    const auto& p = pk.registration_scan[i].mm;
                    ImGui::TextColored(ImVec4(1.0f, 0.7f, 0.4f, 1), "%.1f %.1f %.1f", p.x(), p.y(), p.z());
                } else {
                    ImGui::TextDisabled("pick on scan");
                }
            }
            ImGui::EndTable();
        }
        const bool ready = pk.registration_ct.size() >= 3 && pk.registration_ct.size() == pk.registration_scan.size();
        if (ui::wide_button("Align + ICP", ready && !ctx.stage_running(StageId::Registration)))
            (void)run_action(ctx, "register", {});
        if (ImGui::SmallButton("Clear points")) (void)run_action(ctx, "clear-registration", {});
        ui::stage_line(ctx, StageId::Registration);
        if (auto reg = ctx.plan().output<app::RegistrationOutput>()) {
            ImGui::Text("landmarks RMS %.3f mm", reg->landmark_rms_mm);
            ImGui::Text("ICP %d iterations, RMS %.4f mm, overlap %.0f %%", reg->iterations, reg->rms_mm,
                        100.0 * reg->overlap);
            if (ctx.state().playback.owned_by(key()))
                ImGui::TextColored(ImVec4(0.55f, 0.9f, 0.9f, 1), "playing ICP: step %d / %zu",
                                   ctx.state().playback.frame(static_cast<int>(reg->history.size())) + 1,
                                   reg->history.size());
            if (const auto& t = ctx.plan().truth()) {
                const Eigen::Isometry3d e = t->ct_to_scan.inverse() * reg->ct_to_scan;
                const double angle = Eigen::AngleAxisd(e.linear()).angle() * 180.0 / M_PI;
                const Eigen::Vector3d c = t->axis_origin;
                const double at_tooth = (reg->ct_to_scan * (t->ct_to_scan.inverse() * c) - c).norm();
                ImGui::TextDisabled("vs truth: %.3f deg, %.4f mm at the tooth", angle, at_tooth);
            }
            if (reg->normal_offset_mm != 0.0)
                ImGui::TextDisabled("CT surface offset %.3f mm (fitted)", reg->normal_offset_mm);
            if (ImGui::SmallButton("Replay ICP")) start_replay(ctx);
        }
        ui::heading("DEVIATION");
        ImGui::Checkbox("Colour map (CT vs scan)", &show_deviation_);
        ImGui::SetNextItemWidth(-1);
        ImGui::SliderFloat("##range", &range_mm_, 0.05f, 1.0f, "range ±%.2f mm");
        ImGui::SetNextItemWidth(-1);
        ImGui::SliderFloat("##tol", &tolerance_mm_, 0.0f, 0.2f, "tolerance ±%.3f mm");
        if (!stats_.object.empty())
            ImGui::Text("%s: mean %.3f, max %.3f mm", stats_.object.c_str(), stats_.mean_mm, stats_.max_mm);
        ui::heading("FUSION");
        const bool can_fuse = ctx.plan().has(StageId::Registration) && ctx.plan().has(StageId::ScanCrown) &&
                              !ctx.stage_running(StageId::Fusion);
        if (ui::wide_button("Fuse CT tooth with scan crown", can_fuse)) (void)run_action(ctx, "fuse", {});
        if (!ctx.plan().has(StageId::ScanCrown)) ui::hint("Cut the scan crown in the Margin tool first.");
        ui::stage_line(ctx, StageId::Fusion);
        if (auto f = ctx.plan().output<app::FusionOutput>(); f && !f->from_file)
            ImGui::TextDisabled("crown on the scan: mean %.4f, max %.3f mm", f->crown_mean_distance_mm,
                                f->crown_max_distance_mm);
    }

    nlohmann::json state_json(const ToolContext& ctx) const override {
        const auto& pk = ctx.plan().doc().picks;
        auto reg = ctx.plan().output<app::RegistrationOutput>();
        nlohmann::json j = {{"ct_points", pk.registration_ct.size()},
                            {"scan_points", pk.registration_scan.size()},
                            {"registered", reg != nullptr},
                            {"stale", ctx.plan().stale(StageId::Registration)},
                            {"animating", ctx.state().playback.owned_by(key())},
                            {"iterations", reg ? reg->iterations : 0},
                            {"icp_rms_mm", reg ? reg->rms_mm : 0.0},
                            {"landmark_rms_mm", reg ? reg->landmark_rms_mm : 0.0},
                            {"overlap", reg ? reg->overlap : 0.0},
                            {"deviation_object", stats_.object},
                            {"deviation_mean_mm", stats_.mean_mm},
                            {"deviation_max_mm", stats_.max_mm},
                            {"deviation_vertices", stats_.vertices},
                            {"deviation_computations", computations_}};
        const Eigen::Matrix4d t = ctx.plan().frames().ct_to_scan.matrix();
        nlohmann::json m = nlohmann::json::array();
        for (int r = 0; r < 4; ++r) m.push_back({t(r, 0), t(r, 1), t(r, 2), t(r, 3)});
        j["ct_to_scan"] = m;
        return j;
    }

  private:
    void start_replay(ToolContext& ctx) {
        auto reg = ctx.plan().output<app::RegistrationOutput>();
        if (!reg || reg->history.size() < 2) return;
        ctx.state().playback.start(key(), kReplayStepS * static_cast<double>(reg->history.size()));
    }

    /// The CT points where they are drawn: through the CT tooth's current placement.
    std::vector<Eigen::Vector3d> ct_world(const ToolContext& ctx) const {
        const ViewObject* ct = ctx.state().find(kCtToothObject);
        const Eigen::Isometry3d T = ct ? ct->to_world : ctx.plan().frames().ct_to_scan;
        std::vector<Eigen::Vector3d> out;
        for (const auto& p : ctx.plan().doc().picks.registration_ct) out.push_back(T * p.mm);
        return out;
    }
    std::vector<Eigen::Vector3d> scan_world(const ToolContext& ctx) const {
        std::vector<Eigen::Vector3d> out;
        for (const auto& p : ctx.plan().doc().picks.registration_scan) out.push_back(p.mm);
        return out;
    }

    /// Signed distances are computed when the mesh, its placement or the target change; the
    /// sliders only recolour.
    void refresh_deviation(ToolContext& ctx) {
        AppState& st = ctx.state();
        const bool playing = st.playback.owned_by(key());
        const ViewObject* target = st.find(kScanCrownObject);
        if (!target) target = st.find(kScanObject);
        stats_ = {};
        for (const char* name : {kCtToothObject, kFusedObject}) {
            ViewObject* o = st.find(name);
            if (!o) continue;
            // A tool colours the objects while it is active; the map needs a registration.
            const bool wanted = st.active_tool == key() && show_deviation_ && !playing && target &&
                                target->bvh() && ctx.plan().has(StageId::Registration) && o->visible;
            Cache& c = cache_[name];
            if (!wanted) {
                if (o->field_key == c.field_key && o->field.style == render::FieldStyle::Deviation)
                    o->field.style = render::FieldStyle::None;
                continue;
            }
            DeviationKey k{o->mesh.get(), target->mesh.get(), o->to_world.matrix()};
            if (!(c.key == k)) {
                c.key = k;
                c.values = geo::signed_distances(*o->mesh, o->to_world, *target->mesh, *target->bvh(), 1.0);
                c.field_key = ++next_field_key_;
                ++computations_;
                double sum = 0, mx = 0;
                std::size_t n = 0;
                for (float v : c.values)
                    if (v < geo::kNoDistance) {
                        sum += std::abs(v);
                        mx = std::max(mx, static_cast<double>(std::abs(v)));
                        ++n;
                    }
                c.stats = {name, n ? sum / static_cast<double>(n) : 0.0, mx, n};
            }
            if (o->field_key != c.field_key) {  // another tool's field was on it: upload ours
                o->gpu->set_field(c.values);
                o->field_key = c.field_key;
            }
            o->field.style = render::FieldStyle::Deviation;
            o->field.range_mm = range_mm_;
            o->field.tolerance_mm = tolerance_mm_;
            stats_ = c.stats;
        }
    }

    void draw_legend(ToolContext& ctx) {
        bool shown = false;
        for (const auto& o : ctx.state().objects)
            if (o.visible && o.field.style == render::FieldStyle::Deviation && o.field_key >= (1ull << 63))
                shown = true;
        if (!shown) return;
        char tol[48];
        std::snprintf(tol, sizeof tol, "green: within %.3f mm", tolerance_mm_);
        const float range = range_mm_, tolerance = tolerance_mm_;
        ui::color_legend("CT - scan", tol, -range_mm_, range_mm_,
                         [range, tolerance](float d) { return render::deviation_color(d, range, tolerance); },
                         "%+.3f mm");
    }

    struct Cache {
        DeviationKey key;
        std::vector<float> values;
        std::uint64_t field_key = 0;
        DeviationStats stats;
    };
    std::map<std::string, Cache> cache_;
    std::uint64_t next_field_key_ = 1ull << 63;  // its own range of ViewObject::field_key
    std::size_t computations_ = 0;
    DeviationStats stats_;
    Handle hovered_, dragging_;
    bool show_deviation_ = true;
    float range_mm_ = 0.25f, tolerance_mm_ = 0.03f;
};

}  // namespace

std::unique_ptr<Tool> make_register_tool() { return std::make_unique<RegisterTool>(); }

}  // namespace crownprep::gui

// The Laser tool (stages 11-12): the laser parameters as sliders, the planned path and its time,
// and the robot at work: the handpiece moves from layer to layer, the spot sweeps the hatch, the
// tooth loses material as it goes (only the changed bricks of the simulated surface are rebuilt),
// the path done and still to do drawn differently; at the end the result coloured by residual and
// over-ablation against the design.
//
// The simulation runs on a worker, one step at a time: a step advances it to the playback's time,
// re-extracts the changed bricks' surface (CPU arrays ready to upload) and returns a snapshot of
// where the job is. The window draws from the latest snapshot and uploads the finished bricks, so
// its frame never waits for the simulation: the display stays at its rate at any speed, and at a
// speed the simulation cannot follow the tooth's surface lags the head by a step (tens of ms).

#include <imgui.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <future>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "app/case/stage_runs.h"
#include "app/gui/tools/tool.h"
#include "app/gui/tools/tool_ui.h"
#include "geometry/laser/ablation_simulator.h"
#include "geometry/laser/laser_path.h"
#include "geometry/measure/signed_distance.h"
#include "render/colormap.h"
#include "render/mesh_renderable.h"

namespace crownprep::gui {

namespace {

using app::ParamId;
using app::StageId;

constexpr float kResidualRangeMm = 0.10f, kResidualToleranceMm = 0.02f;

/// A small handpiece along +z from the origin (its nozzle tip): a tapered nozzle and a body.
geo::MeshArrays make_handpiece() {
    geo::MeshArrays m;
    const int n = 32;
    // Rings (z, radius): the nozzle tip, the cone's top, the body, the cap.
    const double rings[][2] = {{0.0, 0.45}, {3.0, 1.1}, {3.0, 1.5}, {15.0, 1.5}, {15.0, 0.0}};
    const int r_count = 5;
    for (int r = 0; r < r_count; ++r)
        for (int i = 0; i < n; ++i) {
            const double a = 2.0 * M_PI * i / n;
            m.positions.emplace_back(rings[r][1] * std::cos(a), rings[r][1] * std::sin(a),
                                     rings[r][0]);
        }
    for (int r = 0; r + 1 < r_count; ++r)
        for (int i = 0; i < n; ++i) {
            const auto a = static_cast<std::uint32_t>(r * n + i),
                       b = static_cast<std::uint32_t>(r * n + (i + 1) % n);
            const auto c = a + static_cast<std::uint32_t>(n), d = b + static_cast<std::uint32_t>(n);
            m.triangles.push_back({a, c, b});
            m.triangles.push_back({b, c, d});
        }
    return m;
}

glm::mat4 frame_along(const Eigen::Vector3d& origin, const Eigen::Vector3d& z_dir) {
    const Eigen::Vector3d z = z_dir.normalized();
    Eigen::Vector3d x = std::abs(z.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
    x = (x - z * z.dot(x)).normalized();
    const Eigen::Vector3d y = z.cross(x);
    glm::mat4 m(1.0f);
    for (int r = 0; r < 3; ++r) {
        m[0][r] = static_cast<float>(x[r]);
        m[1][r] = static_cast<float>(y[r]);
        m[2][r] = static_cast<float>(z[r]);
        m[3][r] = static_cast<float>(origin[r]);
    }
    return m;
}

class LaserTool final : public Tool {
  public:
    const char* key() const override { return "laser"; }
    const char* label() const override { return "Laser"; }
    const char* help() const override {
        return "Plan the laser path, then watch the robot ablate it: play, pause, scrub, step by "
               "layer.";
    }
    std::vector<ToolAction> actions() const override {
        return {
            {"laser", 0, 0, "", "plan the laser path"},
            {"ablate", 0, 0, "", "simulate the whole job (the ablation stage)"},
            {"animate", 0, 1, "[SPEED]",
             "play the ablation (SPEED job seconds per second; default: the job in a minute)"},
            {"animate-to", 1, 1, "FRACTION", "jump the animation to a fraction of the job (0..1)"},
            {"laser-preset", 1, 1, "NAME", "apply a laser preset (published, ...)"}};
    }

    geo::Result<void> run_action(ToolContext& ctx, const std::string& name,
                                 const std::vector<std::string>& args) override {
        if (name == "laser") return ctx.run_stage(StageId::LaserPath, "Plan the laser path");
        if (name == "ablate") return ctx.run_stage(StageId::Ablation, "Simulate the ablation");
        if (name == "laser-preset") {
            const app::ParameterPreset* p = app::find_preset(app::PresetKind::Laser, args[0]);
            if (!p)
                return geo::make_error(geo::ErrorCode::InvalidInput,
                                       "laser-preset: unknown preset '" + args[0] + "'");
            app::ParameterValues next = ctx.plan().doc().parameters;
            if (auto ok = app::apply_preset(*p, next); !ok) return ok;
            ctx.edit("laser preset " + p->label, [next](app::Case& c) { c.parameters = next; });
            return {};
        }
        if (name == "animate") {
            double speed = 0;
            if (!args.empty()) {
                char* end = nullptr;
                speed = std::strtod(args[0].c_str(), &end);
                if (end == args[0].c_str() || !(speed > 0))
                    return geo::make_error(geo::ErrorCode::InvalidInput,
                                           "animate: SPEED must be a positive number");
            }
            return start(ctx, speed);
        }
        if (name == "animate-to") {
            char* end = nullptr;
            const double f = std::strtod(args[0].c_str(), &end);
            if (end == args[0].c_str() || !(f >= 0 && f <= 1))
                return geo::make_error(geo::ErrorCode::InvalidInput,
                                       "animate-to: FRACTION in [0, 1]");
            if (!schedule_ && !creating_.valid())
                if (auto ok = start(ctx, 0); !ok) return ok;
            seek_fraction_ = f;  // applied once the simulator is ready
            return {};
        }
        return Tool::run_action(ctx, name, args);
    }

    bool busy(const ToolContext& ctx) const override {
        // Scripts wait for the simulator, for a pending jump, for a step in flight, for the bricks
        // still to redraw, for the result at the end and while the animation plays.
        // Only while the playback is this tool's: another tool's animation stops the steps, and
        // a script must not wait for work that will not run.
        const bool mine = schedule_ && ctx.state().playback.owned_by(key());
        return creating_.valid() || seek_fraction_.has_value() || stepping_.valid() ||
               (mine && (view_.pending_bricks > 0 || (view_.finished && !finalized_))) ||
               (mine && ctx.state().playback.playing());
    }

    void update(ToolContext& ctx) override {
        // A new path (or design) ends an animation of the old one.
        auto path = ctx.plan().output<app::LaserPathOutput>();
        if (sim_path_ && (!path || path->path != sim_path_)) stop(ctx);
        if (creating_.valid() &&
            creating_.wait_for(std::chrono::seconds(0)) == std::future_status::ready) {
            auto sim = creating_.get();
            if (!sim) {
                ctx.log().error("ablation: " + sim.error().message);
                stop(ctx);
            } else {
                simulation_.sim = std::make_unique<geo::AblationSimulator>(std::move(*sim));
                simulation_.pending.clear();
                schedule_ = std::make_shared<const geo::PathSchedule>(simulation_.sim->schedule());
                view_ = snapshot(simulation_);
                bricks_.clear();
                result_.reset();
                finalized_ = false;
                ctx.state().playback.start(key(), schedule_->total_s(), speed_);
            }
        }
        if (seek_fraction_ && schedule_ && ctx.state().playback.owned_by(key())) {
            ctx.state().playback.seek(*seek_fraction_ * ctx.state().playback.duration());
            ctx.state().playback.pause();
            seek_fraction_.reset();
        }
        // What the animation costs the window's frame (the state reports it): taking in a
        // finished step (the bricks' arrays are ready; the draw uploads them), launching the next.
        const auto frame_start = std::chrono::steady_clock::now();
        // A finished step is taken in even when another tool has the playback now.
        if (stepping_.valid() &&
            stepping_.wait_for(std::chrono::seconds(0)) == std::future_status::ready)
            apply(ctx, stepping_.get());
        if (!schedule_ || !ctx.state().playback.owned_by(key())) return;
        struct Record {
            LaserTool& tool;
            std::chrono::steady_clock::time_point start;
            ~Record() {
                if (tool.frame_ms_.size() < kMaxFrameRecords)
                    tool.frame_ms_.push_back(std::chrono::duration<float, std::milli>(
                                                 std::chrono::steady_clock::now() - start)
                                                 .count());
            }
        } record{*this, frame_start};
        if (stepping_.valid()) return;  // still running: draw from the last snapshot
        // The next step, if the playback has moved or work is left.
        const double t = ctx.state().playback.time();
        const bool back = t + 1e-9 < view_.time_s;
        const bool forward = !view_.finished && t > view_.time_s + 1e-9;
        if (!(back || forward || view_.pending_bricks > 0 || (view_.finished && !finalized_)))
            return;
        StepInputs in{original_, enamel_, design_, sim_path_, sim_options_};
        stepping_ =
            std::async(std::launch::async, [s = std::move(simulation_), t, back, in]() mutable {
                return step(std::move(s), t, back, in);
            });
        simulation_ = {};
    }

    void add_to_scene(const ToolContext& ctx, render::RenderScene& scene, float r) const override {
        const bool animating = schedule_ && ctx.state().playback.owned_by(key());
        if (!animating) return;
        render::Material mat;
        mat.color = {0.91f, 0.78f, 0.55f};
        mat.gloss = 0.45f;
        if (result_) {
            render::DrawObject o;
            o.mesh = result_.get();
            o.material = mat;
            o.field.style = render::FieldStyle::Deviation;
            o.field.range_mm = kResidualRangeMm;
            o.field.tolerance_mm = kResidualToleranceMm;
            scene.objects.push_back(o);
        } else {
            for (const auto& [k, b] : bricks_) {
                render::DrawObject o;
                o.mesh = b.get();
                o.material = mat;
                scene.objects.push_back(o);
            }
        }
        if (result_) return;
        const geo::PathSchedule& schedule = *schedule_;
        const geo::PathSchedule::Position pos = view_.position;
        const geo::LaserPath& path = schedule.path();
        const double t = view_.time_s;
        // The current layer's path: done, still to do, and the line under the spot.
        if (pos.layer >= 0 && pos.layer < static_cast<int>(path.layers.size())) {
            const geo::PathLayer& layer = path.layers[static_cast<std::size_t>(pos.layer)];
            render::Polyline done, todo, now;
            done.segments = todo.segments = now.segments = true;
            done.color = {0.35f, 0.55f, 0.65f, 0.55f};
            todo.color = {0.92f, 0.95f, 1.0f, 0.85f};
            now.color = {1.0f, 0.25f, 0.2f, 1.0f};
            now.width_px = 3.0f;
            for (int i = 0; i < static_cast<int>(layer.polylines.size()); ++i) {
                const geo::PathPolyline& pl = layer.polylines[static_cast<std::size_t>(i)];
                if (!pl.laser || pl.points.size() < 2) continue;
                const auto& timing = schedule.polyline_timing(pos.layer, i);
                render::Polyline& into = i == pos.polyline                              ? now
                                         : t >= timing.last_start_s + timing.duration_s ? done
                                                                                        : todo;
                for (std::size_t k = 0; k + 1 < pl.points.size(); ++k) {
                    into.points.push_back(ui::to_glm(pl.points[k]));
                    into.points.push_back(ui::to_glm(pl.points[k + 1]));
                }
            }
            for (auto* l : {&done, &todo, &now})
                if (!l->points.empty()) scene.polylines.push_back(std::move(*l));
        }
        // The handpiece above the spot, its beam and focus cone.
        const Eigen::Vector3d dir = path.direction.normalized();
        const Eigen::Vector3d spot = pos.head;
        const Eigen::Vector3d tip = spot - kStandoffMm * dir;
        render::DrawObject head;
        head.mesh = &handpiece_;
        head.material.color = {0.78f, 0.80f, 0.84f};
        head.material.gloss = 0.8f;
        head.material.specular = 0.7f;
        head.model = frame_along(tip, -dir);
        scene.objects.push_back(head);
        render::Polyline beam;
        beam.points = {ui::to_glm(tip), ui::to_glm(spot)};
        beam.color =
            pos.laser ? glm::vec4(1.0f, 0.2f, 0.15f, 0.95f) : glm::vec4(0.6f, 0.6f, 0.6f, 0.35f);
        beam.width_px = 2.0f;
        beam.show_hidden = true;
        scene.polylines.push_back(std::move(beam));
        const glm::mat4 f = frame_along(spot, -dir);
        render::Polyline cone;
        cone.segments = true;
        cone.color = {1.0f, 0.45f, 0.3f, 0.6f};
        for (int i = 0; i < 12; ++i) {
            const double a = 2.0 * M_PI * i / 12;
            const glm::vec4 p = f * glm::vec4(0.5f * std::cos(a), 0.5f * std::sin(a), 2.0f, 1.0f);
            cone.points.push_back(glm::vec3(p));
            cone.points.push_back(ui::to_glm(spot));
        }
        scene.polylines.push_back(std::move(cone));
        if (pos.laser)
            scene.markers.push_back({ui::to_glm(spot), 0.35f * r, {1.0f, 0.35f, 0.2f}, true});
    }

    void overlay(ToolContext& ctx) override {
        if (result_ && ctx.state().playback.owned_by(key()))
            ui::color_legend(
                "Result - design", "green: within 0.02 mm", -kResidualRangeMm, kResidualRangeMm,
                [](float d) {
                    return render::deviation_color(d, kResidualRangeMm, kResidualToleranceMm);
                },
                "%+.3f mm");
    }

    void panel(ToolContext& ctx) override {
        ui::hint(help());
        const auto& presets = app::presets(app::PresetKind::Laser);
        ui::width_beside_label("Laser preset");
        if (ImGui::BeginCombo("Laser preset", "(choose)")) {
            for (const auto& p : presets)
                if (ImGui::Selectable(p.label.c_str()))
                    (void)run_action(ctx, "laser-preset", {p.key});
            ImGui::EndCombo();
        }
        for (ParamId id :
             {ParamId::LaserSpotUm, ParamId::LaserOverlap, ParamId::LaserSpeedMmS,
              ParamId::LaserRateKhz, ParamId::LaserLayerMm, ParamId::LaserFinishRounds})
            ui::parameter_slider(ctx, id);
        // The fixed enamel shell matters only where the CBCT gave no enamel surface.
        if (auto fused = ctx.plan().output<app::FusionOutput>(); fused && !fused->enamel)
            ui::parameter_slider(ctx, ParamId::LaserEnamelMm);
        const bool ready = ctx.plan().has(StageId::Preparation);
        if (!ready) ui::hint("Design the preparation first (Design).");
        if (ui::wide_button("Plan the laser path", ready && !ctx.stage_running(StageId::LaserPath)))
            (void)run_action(ctx, "laser", {});
        ui::stage_line(ctx, StageId::LaserPath);
        auto path = ctx.plan().output<app::LaserPathOutput>();
        if (path) {
            ImGui::TextWrapped("Job %.1f min (published system: about 17 min per molar)",
                               path->time_s / 60.0);
            ImGui::Text("%d layers, %.1f mm3, %.2e pulses", path->layers, path->volume_mm3,
                        static_cast<double>(path->pulses));
            if (path->finishing_jobs() > 0)
                ui::hint(("Main job: layers 1-" + std::to_string(path->main_layers()) + "; then " +
                          std::to_string(path->finishing_jobs()) +
                          " finishing job(s) planned from scans of the result")
                             .c_str());
            // Wrapped: at the panel's width the line was cut off mid-word.
            ui::hint(path->enamel_from_cbct
                         ? "Enamel from the CBCT (ablates at half dentine's depth)"
                         : "Enamel: a fixed thickness (none found in a CBCT)");
            // The marked length over all passes: kilometres for a molar (each pass retraces it).
            ImGui::TextWrapped("Marked %.2f km over all passes, beam tilt %.1f deg",
                               path->length_mm * 1e-6, path->tilt_deg);
            if (path->unreachable_mm3 > 1e-3)
                ImGui::TextColored(ImVec4(0.95f, 0.6f, 0.3f, 1), "%.3f mm3 the beam cannot reach",
                                   path->unreachable_mm3);
        }
        ImGui::Separator();
        ui::heading("The robot at work");
        for (ParamId id : {ParamId::AblationVoxelMm, ParamId::RobotNoiseMm})
            ui::parameter_slider(ctx, id);
        Playback& pb = ctx.state().playback;
        const bool mine = pb.owned_by(key()) && schedule_;
        if (!mine) {
            if (ui::wide_button(
                    creating_.valid() ? "Preparing the simulation..." : "Animate the ablation",
                    path && !creating_.valid()))
                (void)start(ctx, 0);
        } else {
            if (ImGui::Button(pb.playing() ? "Pause" : "Play"))
                pb.playing() ? pb.pause() : pb.resume();
            ImGui::SameLine();
            if (ImGui::Button("Next layer")) {
                const auto& p = view_.position;
                const int next = std::min(p.layer + 1, schedule_->num_layers() - 1);
                pb.seek(p.layer + 1 < schedule_->num_layers() ? schedule_->layer_start_s(next)
                                                              : pb.duration());
                pb.pause();
            }
            ImGui::SameLine();
            if (ImGui::Button("Stop")) stop(ctx);
            if (!schedule_) return;
            float minutes = static_cast<float>(pb.time() / 60.0);
            ui::width_beside_label("Job time");
            if (ImGui::SliderFloat("Job time", &minutes, 0.0f,
                                   static_cast<float>(pb.duration() / 60.0), "%.2f min"))
                pb.seek(minutes * 60.0);
            const char* speeds[] = {"real time", "x 10", "x 100", "the job in a minute"};
            // A speed a script asked for (animate SPEED) shows as itself.
            char custom[32];
            std::snprintf(custom, sizeof custom, "x %.0f", speed_);
            ui::width_beside_label("Speed");
            if (ImGui::BeginCombo("Speed", speed_index_ >= 0 ? speeds[speed_index_] : custom)) {
                for (int k = 0; k < 4; ++k)
                    if (ImGui::Selectable(speeds[k], k == speed_index_)) {
                        speed_index_ = k;
                        speed_ = speed_for(k, pb.duration());
                        pb.set_speed(speed_);
                    }
                ImGui::EndCombo();
            }
            const auto& p = view_.position;
            const int secs = static_cast<int>(pb.time());
            const int total = static_cast<int>(pb.duration());
            ImGui::Text("%02d:%02d of %02d:%02d job time, layer %d of %d", secs / 60, secs % 60,
                        total / 60, total % 60, p.layer + 1, schedule_->num_layers());
            // Past the main job's layers the robot is on a finishing job (planned from a scan).
            const std::vector<int>& starts = schedule_->path().finishing_starts;
            const auto job =
                std::upper_bound(starts.begin(), starts.end(), p.layer) - starts.begin();
            if (job > 0)
                ImGui::TextColored(ImVec4(0.55f, 0.8f, 0.95f, 1), "Finishing job %d of %d",
                                   int(job), int(starts.size()));
            ImGui::ProgressBar(static_cast<float>(view_.fraction_removed), ImVec2(-1, 0), nullptr);
            ImGui::Text("%.0f %% removed (%.2f mm3)", 100.0 * view_.fraction_removed,
                        view_.removed_mm3);
            if (metrics_) {
                ImGui::Text("Residual %.3f mm3, max %.3f mm", metrics_->residual.volume_mm3,
                            metrics_->residual.max_mm);
                ImGui::Text("Over-ablation %.3f mm3, max %.3f mm",
                            metrics_->over_ablation.volume_mm3, metrics_->over_ablation.max_mm);
                floor_lines(metrics_->floors);
            }
        }
        if (ui::wide_button("Simulate the whole job (no animation)",
                            path && !ctx.stage_running(StageId::Ablation)))
            (void)run_action(ctx, "ablate", {});
        ui::stage_line(ctx, StageId::Ablation);
        if (auto a = ctx.plan().output<app::AblationOutput>()) {
            const auto& j = a->report;
            if (j.contains("residual") && j["residual"].is_object()) {
                ImGui::Text("Residual max %.3f mm", j["residual"].value("max_mm", 0.0));
                if (j.contains("over_ablation") && j["over_ablation"].is_object())
                    ImGui::Text("Over-ablation max %.3f mm",
                                j["over_ablation"].value("max_mm", 0.0));
                if (j.contains("floors") && j["floors"].is_object()) {
                    const auto& f = j["floors"];
                    geo::FloorDeviation fd;
                    fd.area_mm2 = f.value("area_mm2", 0.0);
                    fd.residual_tolerance_mm = f.value("residual_tolerance_mm", 0.0);
                    fd.residual_beyond = f.value("residual_beyond", 0.0);
                    fd.over_tolerance_mm = f.value("over_tolerance_mm", 0.0);
                    fd.over_beyond = f.value("over_beyond", 0.0);
                    floor_lines(fd);
                }
            }
            // The result measured like any preparation (the evaluator), against the design.
            if (j.contains("measured") && j["measured"].is_object()) {
                const auto& m = j["measured"];
                if (m.contains("error")) {
                    ImGui::TextWrapped("The result could not be measured: %s",
                                       m["error"].get<std::string>().c_str());
                } else {
                    const auto value = [&](const char* key, const char* what) {
                        return m.contains(key) && m[key].contains(what) && m[key][what].is_number()
                                   ? m[key][what].get<double>()
                                   : std::nan("");
                    };
                    ImGui::TextUnformatted("The result, measured (design):");
                    ImGui::Text("  occlusal %.2f mm (%.2f)", value("occlusal_reduction_mm", "mean"),
                                value("occlusal_reduction_mm", "design"));
                    ImGui::Text("  shoulder %.2f mm (%.2f)", value("shoulder_width_mm", "mean"),
                                value("shoulder_width_mm", "design"));
                    ImGui::Text("  convergence %.1f deg (%.1f)", value("convergence_deg", "mean"),
                                value("convergence_deg", "design"));
                }
            }
        }
    }

    nlohmann::json state_json(const ToolContext& ctx) const override {
        auto path = ctx.plan().output<app::LaserPathOutput>();
        nlohmann::json j = {
            {"has_path", path != nullptr},
            {"animating", schedule_ != nullptr && ctx.state().playback.owned_by(key())},
            {"bricks", bricks_.size()},
            {"finished", result_ != nullptr}};
        if (path) {
            j["time_s"] = path->time_s;
            j["layers"] = path->layers;
        }
        if (schedule_) {
            j["job_time_s"] = view_.time_s;
            j["fraction_removed"] = view_.fraction_removed;
            j["layer"] = view_.position.layer;
        }
        if (!frame_ms_.empty()) {
            std::vector<float> ms = frame_ms_;
            std::sort(ms.begin(), ms.end());
            j["frame_update"] = {{"frames", ms.size()},
                                 {"median_ms", ms[ms.size() / 2]},
                                 {"max_ms", ms.back()},
                                 {"steps", steps_}};
        }
        if (metrics_) {
            j["residual_max_mm"] = metrics_->residual.max_mm;
            j["over_ablation_max_mm"] = metrics_->over_ablation.max_mm;
            j["floors_residual_beyond"] = metrics_->floors.residual_beyond;
            j["floors_over_beyond"] = metrics_->floors.over_beyond;
        }
        if (auto a = ctx.plan().output<app::AblationOutput>(); a && a->report.contains("measured"))
            j["measured"] = a->report["measured"];
        return j;
    }

  private:
    /// The floors (occlusal surface, shoulder) against the tolerances: the share within them,
    /// which says whether a max is a speck or a whole surface.
    static void floor_lines(const geo::FloorDeviation& f) {
        if (!(f.area_mm2 > 0)) return;
        ImGui::Text("On the floors (%.0f mm2):", f.area_mm2);
        ImGui::Text("  residual under %.2f mm on %.1f %%", f.residual_tolerance_mm,
                    100.0 * (1.0 - f.residual_beyond));
        ImGui::Text("  over-cut under %.1f um on %.1f %%", 1000.0 * f.over_tolerance_mm,
                    100.0 * (1.0 - f.over_beyond));
    }

    static constexpr double kStandoffMm = 9.0;  ///< nozzle tip to focus (drawn, not simulated)
    /// How long a step re-extracts changed bricks before it hands them over (the rest follow in
    /// the next steps): the surface then catches up with the head ~30 times a second.
    static constexpr std::chrono::milliseconds kStepBrickBudget{30};

    static std::uint64_t brick_id(const geo::BrickKey& b) {
        return (static_cast<std::uint64_t>(b.i & 0xFFFFF) << 40) |
               (static_cast<std::uint64_t>(b.j & 0xFFFFF) << 20) |
               static_cast<std::uint64_t>(b.k & 0xFFFFF);
    }
    static double speed_for(int index, double job_s) {
        switch (index) {
            case 0:
                return 1.0;
            case 1:
                return 10.0;
            case 2:
                return 100.0;
            default:
                return std::max(1.0, job_s / 60.0);
        }
    }

    geo::AblationOptions options(const ToolContext& ctx) const {
        geo::AblationOptions o;
        o.voxel_mm = ctx.plan().doc().parameters.get(ParamId::AblationVoxelMm);
        o.noise = app::robot_noise(ctx.plan().doc().parameters.get(ParamId::RobotNoiseMm));
        o.threads = 2;
        return o;
    }

    geo::Result<void> start(ToolContext& ctx, double speed) {
        auto path = ctx.plan().output<app::LaserPathOutput>();
        auto fused = ctx.plan().output<app::FusionOutput>();
        auto prep = ctx.plan().output<app::PreparationOutput>();
        if (!path || !fused || !prep)
            return geo::make_error(geo::ErrorCode::NotFound,
                                   "animate: plan the laser path first (laser)");
        stop(ctx);
        sim_path_ = path->path;
        original_ = fused->tooth;
        enamel_ = fused->enamel;
        design_ = prep->tooth;
        speed_index_ = speed > 0 ? -1 : 3;
        speed_ = speed > 0 ? speed : std::max(1.0, path->time_s / 60.0);
        sim_options_ = options(ctx);
        const geo::AblationOptions opt = sim_options_;
        auto original = original_;
        auto enamel = enamel_;
        auto p = sim_path_;
        creating_ = std::async(std::launch::async, [original, enamel, p, opt] {
            return geo::AblationSimulator::create(*original, p, opt, enamel.get());
        });
        if (ViewObject* o = ctx.state().find(kFusedObject)) o->visible = false;
        if (ViewObject* o = ctx.state().find(kPreparationObject)) o->visible = false;
        if (handpiece_.num_triangles() == 0)
            handpiece_.set_data(render::prepare_mesh_data(make_handpiece()));
        return {};
    }

    void stop(ToolContext& ctx) {
        if (creating_.valid()) creating_.wait();
        creating_ = {};
        if (stepping_.valid()) stepping_.wait();
        stepping_ = {};
        if (ctx.state().playback.owned_by(key())) ctx.state().playback.stop();
        simulation_ = {};
        schedule_.reset();
        view_ = {};
        sim_path_.reset();
        bricks_.clear();
        result_.reset();
        metrics_.reset();
        finalized_ = false;
        frame_ms_.clear();
        steps_ = 0;
        seek_fraction_.reset();
        if (ViewObject* o = ctx.state().find(kPreparationObject)) o->visible = true;
    }

    /// The simulator and its changed bricks not re-extracted yet: the window's between steps,
    /// the worker's during one (so the two never touch it at once).
    struct Simulation {
        std::unique_ptr<geo::AblationSimulator> sim;
        std::map<std::uint64_t, geo::BrickKey> pending;
    };
    /// Where the job is, as the last step left it: what the window draws and prints.
    struct SimView {
        double time_s = 0.0;
        geo::PathSchedule::Position position;
        double fraction_removed = 0.0, removed_mm3 = 0.0;
        bool finished = false;
        std::size_t pending_bricks = 0;
    };
    /// What a step needs besides the simulation (to start over when scrubbing back; the design
    /// for the result at the end).
    struct StepInputs {
        app::MeshPtr original, enamel, design;
        std::shared_ptr<const geo::LaserPath> path;
        geo::AblationOptions options;
    };
    struct StepResult {
        Simulation simulation;
        SimView view;
        bool restarted = false;  ///< a fresh simulator: `bricks` replace every brick
        /// Re-extracted bricks (no data: the brick holds no surface any more).
        std::vector<std::pair<std::uint64_t, std::optional<render::MeshGpuData>>> bricks;
        /// At the end: the whole result, its distance to the design per vertex, the metrics.
        bool final = false;
        std::optional<render::MeshGpuData> result;
        std::vector<float> result_field;
        std::optional<geo::AblationMetrics> metrics;
        std::string error;
    };

    static SimView snapshot(const Simulation& s) {
        return {s.sim->time_s(),      s.sim->position(), s.sim->fraction_removed(),
                s.sim->removed_mm3(), s.sim->finished(), s.pending.size()};
    }

    /// One step on the worker: to job time t (a fresh simulator first when t is behind it), the
    /// changed bricks' surface within a time budget (all of them after a restart, since the old
    /// bricks are all replaced), and at the very end the result against the design.
    static StepResult step(Simulation s, double t, bool restart, const StepInputs& in) {
        StepResult r;
        if (restart) {
            auto fresh =
                geo::AblationSimulator::create(*in.original, in.path, in.options, in.enamel.get());
            if (!fresh) {
                r.error = fresh.error().message;
                r.view = snapshot(s);
                r.simulation = std::move(s);
                return r;
            }
            s.sim = std::make_unique<geo::AblationSimulator>(std::move(*fresh));
            s.pending.clear();
            r.restarted = true;
        }
        if (t > s.sim->time_s())
            if (auto ok = s.sim->advance_to(t); !ok) r.error = ok.error().message;
        for (const geo::BrickKey& b : s.sim->take_dirty_bricks()) s.pending.emplace(brick_id(b), b);
        const auto t0 = std::chrono::steady_clock::now();
        while (!s.pending.empty() &&
               (restart || std::chrono::steady_clock::now() - t0 < kStepBrickBudget)) {
            const auto [id, key] = *s.pending.begin();
            s.pending.erase(s.pending.begin());
            geo::MeshArrays piece = s.sim->brick_surface(key);
            if (piece.triangles.empty())
                r.bricks.emplace_back(id, std::nullopt);
            else
                r.bricks.emplace_back(id, render::prepare_mesh_data(piece));
        }
        if (s.sim->finished() && s.pending.empty()) {
            r.final = true;
            finish(*s.sim, in.design.get(), r);
        }
        r.view = snapshot(s);
        r.simulation = std::move(s);
        return r;
    }

    /// The end of the job: the whole result once, coloured by its distance to the design.
    static void finish(const geo::AblationSimulator& sim, const geo::TriMesh* design,
                       StepResult& r) {
        auto surface = sim.surface();
        if (!surface) {
            r.error = surface.error().message;
            return;
        }
        auto mesh = geo::build_trimesh(*surface);
        if (!mesh) {
            r.error = mesh.error().message;
            return;
        }
        r.result = render::prepare_mesh_data(*mesh);
        if (!design) return;
        const geo::TriangleBvh bvh(*design);
        r.result_field =
            geo::signed_distances(*mesh, Eigen::Isometry3d::Identity(), *design, bvh, 2.0);
        if (auto m = sim.compare(*design)) r.metrics = *m;
    }

    /// Takes a finished step in on the window's thread: the simulation back, the snapshot, the
    /// bricks uploaded at the next draw, the result at the end.
    void apply(ToolContext& ctx, StepResult r) {
        ++steps_;
        simulation_ = std::move(r.simulation);
        view_ = r.view;
        if (!r.error.empty()) ctx.log().error("ablation: " + r.error);
        if (r.restarted) {
            bricks_.clear();
            result_.reset();
            metrics_.reset();
            finalized_ = false;
        }
        for (auto& [id, data] : r.bricks) {
            if (!data) {
                bricks_.erase(id);
                continue;
            }
            auto& b = bricks_[id];
            if (!b) b = std::make_unique<render::MeshRenderable>();
            b->set_data(std::move(*data));
        }
        if (r.final) {
            finalized_ = true;
            if (r.result) {
                result_ = std::make_unique<render::MeshRenderable>();
                result_->set_data(std::move(*r.result));
                if (!r.result_field.empty()) result_->set_field(std::move(r.result_field));
                metrics_ = r.metrics;
                bricks_.clear();
                ctx.log().info("ablation finished");
            }
        }
    }

    std::future<geo::Result<geo::AblationSimulator>> creating_;
    std::future<StepResult> stepping_;
    Simulation simulation_;                              ///< empty while a step is in flight
    std::shared_ptr<const geo::PathSchedule> schedule_;  ///< set while an animation exists
    SimView view_;
    geo::AblationOptions sim_options_;
    std::shared_ptr<const geo::LaserPath> sim_path_;
    app::MeshPtr original_, design_, enamel_;  // enamel_: from the CBCT, may be null
    std::map<std::uint64_t, std::unique_ptr<render::MeshRenderable>> bricks_;
    std::unique_ptr<render::MeshRenderable> result_;
    std::optional<geo::AblationMetrics> metrics_;
    bool finalized_ = false;  ///< the last step ran (the result is shown unless it failed)
    /// The animation's share of each window frame while it runs (ms), and the steps taken in.
    static constexpr std::size_t kMaxFrameRecords = 1 << 16;
    std::vector<float> frame_ms_;
    int steps_ = 0;
    mutable render::MeshRenderable handpiece_;
    double speed_ = 1.0;
    int speed_index_ = 3;
    std::optional<double> seek_fraction_;
};

}  // namespace

std::unique_ptr<Tool> make_laser_tool() {
    return std::make_unique<LaserTool>();
}

}  // namespace crownprep::gui

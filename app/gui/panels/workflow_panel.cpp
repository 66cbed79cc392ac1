// The planning tools' panels: the tool column on the right, the CBCT slice strip at the bottom,
// and the labels and legend drawn over the 3-D view.

#include <imgui.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "app/gui/panels/panels.h"
#include "geometry/volume/volume_slice.h"
#include "render/colormap.h"

namespace crownprep::gui {

namespace {

constexpr float kRightWidth = 340.0f;

ImU32 rgba(float r, float g, float b, float a = 1.0f) {
    return ImGui::GetColorU32(ImVec4(r, g, b, a));
}

void heading(const char* text) {
    ImGui::Spacing();
    ImGui::PushStyleColor(ImGuiCol_Text, ImVec4(0.55f, 0.78f, 0.80f, 1.0f));
    ImGui::TextUnformatted(text);
    ImGui::PopStyleColor();
    ImGui::Separator();
}

bool wide_button(const char* label, bool enabled = true) {
    if (!enabled) ImGui::BeginDisabled();
    const bool pressed = ImGui::Button(label, ImVec2(-1, 0));
    if (!enabled) ImGui::EndDisabled();
    return pressed;
}

void hint(const char* text) {
    ImGui::PushTextWrapPos(0.0f);
    ImGui::TextDisabled("%s", text);
    ImGui::PopTextWrapPos();
}

void cbct_tool(AppState& state) {
    auto& cbct = state.flow.cbct;
    if (!cbct.volume) {
        hint(
            "No CBCT in this case. Open a case whose inputs name a DICOM folder (the sample case "
            "has one).");
        return;
    }
    const auto& v = *cbct.volume;
    ImGui::Text("%d x %d x %d voxels, %.2f x %.2f x %.2f mm", v.dims[0], v.dims[1], v.dims[2],
                v.spacing_mm.x(), v.spacing_mm.y(), v.spacing_mm.z());
    ImGui::TextUnformatted("Window");
    for (const auto& preset : kWindowPresets) {
        ImGui::SameLine();
        if (ImGui::SmallButton(preset.name)) {
            cbct.window = preset.window;
            cbct.level = preset.level;
            cbct.revision++;
        }
    }
    ImGui::SetNextItemWidth(-1);
    if (ImGui::DragFloat("##window", &cbct.window, 10.0f, 1.0f, 8000.0f, "window %.0f HU"))
        cbct.revision++;
    ImGui::SetNextItemWidth(-1);
    if (ImGui::DragFloat("##level", &cbct.level, 10.0f, -1000.0f, 4000.0f, "level %.0f HU"))
        cbct.revision++;
    if (ImGui::Checkbox("Slices in 3-D", &cbct.planes_in_3d)) cbct.revision++;
    ImGui::SameLine();
    ImGui::Checkbox("Panes", &cbct.show_panes);
    if (ImGui::SmallButton("Frame the CBCT")) state.queue(CommandKind::Fit, kFitCbct);
    ImGui::Checkbox("Volume", &cbct.volume_render);
    if (cbct.volume_render) {
        ImGui::SameLine();
        ImGui::SetNextItemWidth(110.0f * ImGui::GetFontSize() / 17.0f);
        const char* presets[] = {"Teeth", "Bone"};
        ImGui::Combo("##vr_preset", &cbct.volume_preset, presets, 2);
        ImGui::SameLine();
        ImGui::SetNextItemWidth(-1);
        ImGui::SliderFloat("##vr_opacity", &cbct.volume_opacity, 0.05f, 2.0f, "opacity %.2f");
    }
    if (ImGui::Checkbox("Scan contour", &cbct.overlay_scan)) cbct.revision++;
    ImGui::SameLine();
    if (ImGui::Checkbox("Tooth contour", &cbct.overlay_tooth)) cbct.revision++;
    heading("SEGMENTATION");
    float iso = static_cast<float>(cbct.iso_hu);
    ImGui::SetNextItemWidth(-1);
    if (ImGui::SliderFloat("##iso", &iso, 300.0f, 3000.0f, "tooth threshold %.0f HU"))
        cbct.iso_hu = iso;
    if (cbct.seed)
        ImGui::Text("seed  %.2f, %.2f, %.2f mm", cbct.seed->x(), cbct.seed->y(), cbct.seed->z());
    else
        hint("Click on the tooth in a slice pane to place the seed.");
    if (wide_button("Segment tooth from seed", cbct.seed.has_value() && !state.job.running()))
        state.queue(CommandKind::Action, "segment");
}

void register_tool(AppState& state) {
    auto& reg = state.flow.registration;
    hint(
        "Click matching points: on the CT tooth (blue) and on the scan (orange), in the same "
        "order. "
        "Drag a point to move it, right-click to delete it.");
    const std::size_t n = std::max(reg.ct_points.size(), reg.scan_points.size());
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
            if (i < reg.ct_points.size())
                ImGui::TextColored(ImVec4(0.45f, 0.7f, 1.0f, 1), "%.1f %.1f %.1f",
                                   reg.ct_points[i].x(), reg.ct_points[i].y(),
                                   reg.ct_points[i].z());
            else
                ImGui::TextDisabled("pick on CT");
            ImGui::TableNextColumn();
            if (i < reg.scan_points.size())
                ImGui::TextColored(ImVec4(1.0f, 0.7f, 0.4f, 1), "%.1f %.1f %.1f",
                                   reg.scan_points[i].x(), reg.scan_points[i].y(),
                                   reg.scan_points[i].z());
            else
                ImGui::TextDisabled("pick on scan");
        }
        ImGui::EndTable();
    }
    const bool ready = reg.ct_points.size() >= 3 && reg.ct_points.size() == reg.scan_points.size();
    if (wide_button("Align + ICP", ready && !state.job.running()))
        state.queue(CommandKind::Action, "register");
    if (ImGui::SmallButton("Clear points")) state.queue(CommandKind::Action, "clear-registration");
    if (reg.registered) {
        ImGui::Text("landmarks RMS %.3f mm", reg.landmark_rms_mm);
        ImGui::Text("ICP %d iterations, RMS %.4f mm", reg.iterations, reg.icp_rms_mm);
        ImGui::Text("overlap %.0f %%", 100.0 * reg.overlap);
        if (reg.history_frame >= 0)
            ImGui::TextColored(ImVec4(0.55f, 0.9f, 0.9f, 1), "playing ICP: step %d / %zu",
                               reg.history_frame, reg.history.size());
        if (state.flow.truth_ct_to_scan && !reg.scan_points.empty()) {
            const Eigen::Isometry3d e = state.flow.truth_ct_to_scan->inverse() * reg.ct_to_scan;
            const double angle = Eigen::AngleAxisd(e.linear()).angle() * 180.0 / M_PI;
            // Displacement error at the picked points' centre (on the crown), not at the CT origin.
            Eigen::Vector3d c = Eigen::Vector3d::Zero();
            for (const auto& p : reg.scan_points) c += p;
            c /= static_cast<double>(reg.scan_points.size());
            const double at_crown =
                (reg.ct_to_scan * (state.flow.truth_ct_to_scan->inverse() * c) - c).norm();
            ImGui::TextDisabled("vs truth: %.3f deg, %.4f mm at the crown", angle, at_crown);
        }
        if (reg.normal_offset_mm != 0.0)
            ImGui::TextDisabled("CT surface offset %.3f mm (fitted)", reg.normal_offset_mm);
        if (ImGui::SmallButton("Replay ICP") && !reg.history.empty()) {
            reg.history_frame = 0;
            reg.frame_counter = 0;
        }
    }
    heading("DEVIATION");
    if (ImGui::Checkbox("Colour map (CT vs scan)", &reg.show_deviation))
        state.queue(CommandKind::Action, "deviation");
    ImGui::SetNextItemWidth(-1);
    if (ImGui::SliderFloat("##range", &reg.deviation_range_mm, 0.05f, 1.0f, "range ±%.2f mm"))
        state.queue(CommandKind::Action, "deviation");
    ImGui::SetNextItemWidth(-1);
    if (ImGui::SliderFloat("##tol", &reg.deviation_tolerance_mm, 0.0f, 0.2f, "tolerance ±%.3f mm"))
        state.queue(CommandKind::Action, "deviation");
    if (!reg.deviation_object.empty())
        ImGui::Text("%s: mean %.3f, max %.3f mm", reg.deviation_object.c_str(),
                    reg.deviation_mean_mm, reg.deviation_max_mm);
    heading("FUSION");
    const bool can_fuse = reg.registered && state.find(kScanCrownObject) && !state.job.running();
    if (wide_button("Fuse CT tooth with scan crown", can_fuse))
        state.queue(CommandKind::Action, "fuse");
    if (!state.find(kScanCrownObject)) hint("Cut the scan crown in the Margin tool first.");
}

void margin_tool(AppState& state) {
    auto& mg = state.flow.margin;
    if (!mg.tracer || mg.tracer_object != mg.object) {
        hint("Preparing the margin search on the scan...");
        return;
    }
    hint(
        "Click along the gingival margin; the path follows the crease. Drag a point to move it, "
        "right-click to delete it; a click near the line inserts a point there.");
    ImGui::Checkbox("Live path under the cursor", &mg.live_preview);
    ImGui::Text("%zu points", mg.picks.size());
    if (!mg.loop.empty()) {
        ImGui::SameLine();
        ImGui::Text("  loop %.2f mm, traced in %.2f ms", mg.length_mm, mg.last_update_ms);
    }
    if (!mg.error.empty()) {
        ImGui::PushTextWrapPos(0.0f);
        ImGui::TextColored(ImVec4(1.0f, 0.55f, 0.45f, 1), "%s", mg.error.c_str());
        ImGui::PopTextWrapPos();
    }
    if (ImGui::Button("Propose from curvature")) state.queue(CommandKind::Action, "propose-margin");
    ImGui::SameLine();
    if (ImGui::Button("Clear")) state.queue(CommandKind::Action, "clear-margin");
    if (wide_button("Cut along the margin",
                    mg.loop.size() >= 3 && mg.error.empty() && !state.job.running()))
        state.queue(CommandKind::Action, "cut");
}

void axis_tool(AppState& state) {
    auto& ax = state.flow.axis;
    hint(
        "Click the origin on the crown (the central fossa): the geodesic distance from it is split "
        "into "
        "layers, their centres fitted by the long axis.");
    ImGui::SetNextItemWidth(-1);
    ImGui::SliderInt("##layers", &ax.layers, 3, 40, "%d layers");
    if (wide_button("Compute the long axis", ax.origin.has_value() && !state.job.running()))
        state.queue(CommandKind::Action, "axis");
    if (ax.has_axis) {
        ImGui::Text("on %s: %zu layer centres", ax.object.c_str(), ax.centres.size());
        ImGui::Text("direction %.3f %.3f %.3f", ax.axis_direction.x(), ax.axis_direction.y(),
                    ax.axis_direction.z());
        if (ax.angle_to_truth_deg >= 0)
            ImGui::TextDisabled("vs truth: %.2f deg", ax.angle_to_truth_deg);
    }
}

}  // namespace

void workflow_panel(AppState& state, const PanelLayout& layout) {
    const float margin = 12.0f * layout.scale, width = kRightWidth * layout.scale;
    const ImGuiViewport* vp = ImGui::GetMainViewport();
    ImGui::SetNextWindowPos(
        ImVec2(vp->WorkPos.x + vp->WorkSize.x - width - margin, vp->WorkPos.y + margin),
        ImGuiCond_Always);
    ImGui::SetNextWindowSizeConstraints(
        ImVec2(width, 0), ImVec2(width, vp->WorkSize.y - layout.status_height - 2 * margin));
    ImGui::Begin("Plan", nullptr,
                 ImGuiWindowFlags_NoMove | ImGuiWindowFlags_AlwaysAutoResize |
                     ImGuiWindowFlags_NoCollapse | ImGuiWindowFlags_NoTitleBar |
                     ImGuiWindowFlags_NoSavedSettings);
    heading("PLAN");
    const Tool tools[] = {Tool::View, Tool::Cbct, Tool::Register, Tool::Margin, Tool::Axis};
    const char* labels[] = {"View", "CBCT", "Register", "Margin", "Axis"};
    for (int i = 0; i < 5; ++i) {
        if (i) ImGui::SameLine(0, 2.0f * layout.scale);
        const bool active = state.flow.tool == tools[i];
        if (active)
            ImGui::PushStyleColor(ImGuiCol_Button, ImGui::GetStyle().Colors[ImGuiCol_ButtonActive]);
        if (ImGui::Button(labels[i])) {
            state.flow.tool = tools[i];
            if (tools[i] == Tool::Margin) state.queue(CommandKind::Action, "margin-tool");
            if (tools[i] == Tool::Cbct && !state.flow.registration.registered)
                state.queue(CommandKind::Fit, kFitCbct);
        }
        if (active) ImGui::PopStyleColor();
    }
    switch (state.flow.tool) {
        case Tool::View:
            hint("Orbit, pan and pick. Choose a tool to plan: CBCT, Register, Margin, Axis.");
            break;
        case Tool::Cbct:
            cbct_tool(state);
            break;
        case Tool::Register:
            register_tool(state);
            break;
        case Tool::Margin:
            margin_tool(state);
            break;
        case Tool::Axis:
            axis_tool(state);
            break;
    }
    ImGui::End();
}

void slice_panes(AppState& state, const PanelLayout& layout) {
    auto& cbct = state.flow.cbct;
    const bool wanted = state.flow.tool == Tool::Cbct || state.flow.tool == Tool::Register;
    if (!cbct.volume || !cbct.show_panes || !wanted || !cbct.textures[0]) return;
    const float margin = 12.0f * layout.scale;
    const ImGuiViewport* vp = ImGui::GetMainViewport();
    const float left = vp->WorkPos.x + layout.sidebar_width + 2 * margin;
    const float right = vp->WorkPos.x + vp->WorkSize.x - kRightWidth * layout.scale - 2 * margin;
    const float pane =
        std::min((right - left) / 3.0f - 10.0f * layout.scale, 0.34f * vp->WorkSize.y);
    const float height = pane + ImGui::GetFrameHeightWithSpacing() * 2.2f;
    ImGui::SetNextWindowPos(
        ImVec2(left, vp->WorkPos.y + vp->WorkSize.y - layout.status_height - height - margin),
        ImGuiCond_Always);
    ImGui::SetNextWindowSize(ImVec2(right - left, height), ImGuiCond_Always);
    ImGui::Begin("CBCT slices", nullptr,
                 ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoCollapse |
                     ImGuiWindowFlags_NoTitleBar | ImGuiWindowFlags_NoSavedSettings |
                     ImGuiWindowFlags_NoScrollbar | ImGuiWindowFlags_NoScrollWithMouse);
    const char* names[] = {"Axial", "Coronal", "Sagittal"};
    const ImU32 frame_colors[] = {rgba(0.35f, 0.85f, 0.55f), rgba(0.35f, 0.65f, 1.0f),
                                  rgba(1.0f, 0.7f, 0.3f)};
    ImGuiIO& io = ImGui::GetIO();
    for (int a = 0; a < 3; ++a) {
        if (a) ImGui::SameLine();
        ImGui::BeginGroup();
        ImGui::PushID(a);
        const int fixed = geo::fixed_index_of(geo::SliceAxis(a));
        const int n = cbct.volume->dims[fixed];
        ImGui::SetNextItemWidth(pane);
        char label[64];
        std::snprintf(label, sizeof label, "%s %%d / %d", names[a], n - 1);
        if (ImGui::SliderInt("##slice", &cbct.slice[a], 0, n - 1, label)) cbct.revision++;
        // Fit the slice in the square pane with its true aspect (anisotropic voxels).
        const float w_mm = cbct.image_w[a] * cbct.pixel_mm_u[a],
                    h_mm = cbct.image_h[a] * cbct.pixel_mm_v[a];
        const float s = std::min(pane / std::max(w_mm, 1e-3f), pane / std::max(h_mm, 1e-3f));
        const ImVec2 size(w_mm * s, h_mm * s);
        const ImVec2 cursor = ImGui::GetCursorScreenPos();
        const ImVec2 origin(cursor.x + 0.5f * (pane - size.x), cursor.y + 0.5f * (pane - size.y));
        ImGui::InvisibleButton(
            "##pane", ImVec2(pane, pane),
            ImGuiButtonFlags_MouseButtonLeft | ImGuiButtonFlags_MouseButtonRight);
        ImDrawList* dl = ImGui::GetWindowDrawList();
        dl->AddRectFilled(cursor, ImVec2(cursor.x + pane, cursor.y + pane), rgba(0, 0, 0));
        // Row 0 of the texture is v = 0; slices with v along the patient's feet-head axis show head
        // up.
        const bool flip_v = a != 0;
        const ImVec2 uv0(0, flip_v ? 1.0f : 0.0f), uv1(1, flip_v ? 0.0f : 1.0f);
        dl->AddImage(reinterpret_cast<ImTextureID>(static_cast<std::intptr_t>(cbct.textures[a])),
                     origin, ImVec2(origin.x + size.x, origin.y + size.y), uv0, uv1);
        const float px_u = size.x / std::max(cbct.image_w[a], 1),
                    px_v = size.y / std::max(cbct.image_h[a], 1);
        auto to_screen = [&](float u, float v) {
            const float y = flip_v ? (cbct.image_h[a] - 0.5f - v) : (v + 0.5f);
            return ImVec2(origin.x + (u + 0.5f) * px_u, origin.y + y * px_v);
        };
        dl->PushClipRect(origin, ImVec2(origin.x + size.x, origin.y + size.y), true);
        // Crosshair: where the other two slices cut this one.
        const auto [iu, iv] = geo::image_indices_of(geo::SliceAxis(a));
        for (int other = 0; other < 3; ++other) {
            if (other == a) continue;
            const int f = geo::fixed_index_of(geo::SliceAxis(other));
            const float at = static_cast<float>(cbct.slice[other]);
            if (f == iu)
                dl->AddLine(to_screen(at, -0.5f), to_screen(at, cbct.image_h[a] - 0.5f),
                            frame_colors[other] & 0x80FFFFFF);
            if (f == iv)
                dl->AddLine(to_screen(-0.5f, at), to_screen(cbct.image_w[a] - 0.5f, at),
                            frame_colors[other] & 0x80FFFFFF);
        }
        const float thick = 1.6f * layout.scale;
        for (std::size_t i = 0; i + 1 < cbct.scan_contour[a].size(); i += 2)
            dl->AddLine(to_screen(cbct.scan_contour[a][i].x(), cbct.scan_contour[a][i].y()),
                        to_screen(cbct.scan_contour[a][i + 1].x(), cbct.scan_contour[a][i + 1].y()),
                        rgba(1.0f, 0.62f, 0.2f), thick);
        for (std::size_t i = 0; i + 1 < cbct.tooth_contour[a].size(); i += 2)
            dl->AddLine(
                to_screen(cbct.tooth_contour[a][i].x(), cbct.tooth_contour[a][i].y()),
                to_screen(cbct.tooth_contour[a][i + 1].x(), cbct.tooth_contour[a][i + 1].y()),
                rgba(0.3f, 0.9f, 1.0f), thick);
        if (cbct.seed) {
            const Eigen::Vector3d ijk = cbct.volume->patient_to_voxel(*cbct.seed);
            if (std::abs(ijk[fixed] - cbct.slice[a]) < 1.5) {
                const ImVec2 c = to_screen(float(ijk[iu]), float(ijk[iv]));
                dl->AddCircle(c, 5.0f * layout.scale, rgba(0.3f, 1.0f, 0.5f), 16, 2.0f);
            }
        }
        dl->PopClipRect();
        dl->AddRect(cursor, ImVec2(cursor.x + pane, cursor.y + pane), frame_colors[a], 3.0f);
        if (ImGui::IsItemHovered()) {
            if (io.MouseWheel != 0.0f) {
                cbct.slice[a] = std::clamp(cbct.slice[a] + (io.MouseWheel > 0 ? 1 : -1), 0, n - 1);
                cbct.revision++;
            }
            const float u = (io.MousePos.x - origin.x) / px_u - 0.5f;
            const float yv = (io.MousePos.y - origin.y) / px_v;
            const float v = flip_v ? cbct.image_h[a] - 0.5f - yv : yv - 0.5f;
            if (u >= -0.5f && v >= -0.5f && u < cbct.image_w[a] - 0.5f &&
                v < cbct.image_h[a] - 0.5f) {
                std::array<int, 3> ijk{};
                ijk[fixed] = cbct.slice[a];
                ijk[iu] = std::clamp(static_cast<int>(std::lround(u)), 0, cbct.image_w[a] - 1);
                ijk[iv] = std::clamp(static_cast<int>(std::lround(v)), 0, cbct.image_h[a] - 1);
                ImGui::SetTooltip(
                    "%d HU  (voxel %d, %d, %d)\nclick: seed + cross  wheel: scroll  right-drag: "
                    "window/level",
                    cbct.volume->at(ijk[0], ijk[1], ijk[2]), ijk[0], ijk[1], ijk[2]);
                if (ImGui::IsItemClicked(ImGuiMouseButton_Left))
                    cbct.pending_click = CbctState::SliceClick{a, u, v};
            }
            if (ImGui::IsMouseDragging(ImGuiMouseButton_Right) &&
                (io.MouseDelta.x != 0 || io.MouseDelta.y != 0)) {
                cbct.window = std::clamp(cbct.window + 8.0f * io.MouseDelta.x, 1.0f, 8000.0f);
                cbct.level = std::clamp(cbct.level - 8.0f * io.MouseDelta.y, -1000.0f, 4000.0f);
                cbct.revision++;
            }
        }
        ImGui::PopID();
        ImGui::EndGroup();
    }
    ImGui::TextColored(ImVec4(1.0f, 0.62f, 0.2f, 1), "- scan");
    ImGui::SameLine();
    ImGui::TextColored(ImVec4(0.3f, 0.9f, 1.0f, 1), "- CT tooth");
    ImGui::SameLine();
    if (!state.flow.registration.registered)
        ImGui::TextDisabled("  (scan contour appears once the CT is registered to the scan)");
    else
        ImGui::TextDisabled("  W %.0f  L %.0f HU", cbct.window, cbct.level);
    ImGui::End();
}

void view_overlay(AppState& state, const PanelLayout& layout) {
    ImDrawList* dl = ImGui::GetBackgroundDrawList();
    const ImGuiIO& io = ImGui::GetIO();
    const float aspect = io.DisplaySize.x / std::max(io.DisplaySize.y, 1.0f);
    const glm::mat4 vp = state.camera.projection_matrix(aspect) * state.camera.view_matrix();
    auto project = [&](const Eigen::Vector3d& p, ImVec2& out) {
        const glm::vec4 c = vp * glm::vec4(float(p.x()), float(p.y()), float(p.z()), 1.0f);
        if (c.w <= 0) return false;
        out = ImVec2((0.5f * c.x / c.w + 0.5f) * io.DisplaySize.x,
                     (0.5f - 0.5f * c.y / c.w) * io.DisplaySize.y);
        return true;
    };
    auto label = [&](const Eigen::Vector3d& p, int number, ImU32 color) {
        ImVec2 s;
        if (!project(p, s)) return;
        char text[16];
        std::snprintf(text, sizeof text, "%d", number);
        const ImVec2 at(s.x + 8 * layout.scale, s.y - 20 * layout.scale);
        const ImVec2 sz = ImGui::CalcTextSize(text);
        dl->AddRectFilled(ImVec2(at.x - 3, at.y - 1), ImVec2(at.x + sz.x + 3, at.y + sz.y + 1),
                          rgba(0.08f, 0.09f, 0.11f, 0.8f), 4.0f);
        dl->AddText(at, color, text);
    };
    const auto& reg = state.flow.registration;
    if (state.flow.tool == Tool::Register) {
        const ViewObject* ct = state.find(kCtToothObject);
        const Eigen::Isometry3d T = ct ? ct->to_world : reg.ct_to_scan;
        for (std::size_t i = 0; i < reg.ct_points.size(); ++i)
            label(T * reg.ct_points[i], int(i) + 1, rgba(0.5f, 0.75f, 1.0f));
        for (std::size_t i = 0; i < reg.scan_points.size(); ++i)
            label(reg.scan_points[i], int(i) + 1, rgba(1.0f, 0.72f, 0.4f));
    }
    if (state.flow.tool == Tool::Margin) {
        const ViewObject* o = state.find(state.flow.margin.object);
        const Eigen::Isometry3d T = o ? o->to_world : Eigen::Isometry3d::Identity();
        for (std::size_t i = 0; i < state.flow.margin.picks.size(); ++i)
            label(T * state.flow.margin.picks[i], int(i) + 1, rgba(1.0f, 0.75f, 0.45f));
    }
    // Deviation legend, when an object shows the map.
    bool shown = false;
    for (const auto& o : state.objects)
        if (o.visible && o.field.style == render::FieldStyle::Deviation) shown = true;
    if (!shown) return;
    const float range = reg.deviation_range_mm, tol = reg.deviation_tolerance_mm;
    const float x = io.DisplaySize.x - (kRightWidth + 160.0f) * layout.scale;
    const float y0 = 60.0f * layout.scale, h = 200.0f * layout.scale, w = 18.0f * layout.scale;
    dl->AddRectFilled(ImVec2(x - 10 * layout.scale, y0 - 30 * layout.scale),
                      ImVec2(x + w + 135 * layout.scale, y0 + h + 40 * layout.scale),
                      rgba(0.08f, 0.09f, 0.11f, 0.75f), 6.0f);
    dl->AddText(ImVec2(x - 4 * layout.scale, y0 - 26 * layout.scale), rgba(0.9f, 0.9f, 0.9f),
                "CT - scan");
    char tol_text[48];
    std::snprintf(tol_text, sizeof tol_text, "green: within %.3f mm", tol);
    dl->AddText(ImVec2(x - 4 * layout.scale, y0 + h + 18 * layout.scale), rgba(0.75f, 0.85f, 0.78f),
                tol_text);
    const int steps = 64;
    for (int i = 0; i < steps; ++i) {
        const float d0 = range * (1.0f - 2.0f * i / steps);
        const glm::vec3 c = render::deviation_color(d0, range, tol);
        dl->AddRectFilled(ImVec2(x, y0 + h * i / steps),
                          ImVec2(x + w, y0 + h * (i + 1) / steps + 1), rgba(c.r, c.g, c.b));
    }
    const float ticks[] = {range, range / 2, 0.0f, -range / 2, -range};
    for (float t : ticks) {
        const float y = y0 + h * (0.5f - 0.5f * t / range);
        char text[32];
        std::snprintf(text, sizeof text, "%+.3f mm", t);
        dl->AddLine(ImVec2(x + w, y), ImVec2(x + w + 4, y), rgba(0.9f, 0.9f, 0.9f));
        dl->AddText(ImVec2(x + w + 7 * layout.scale, y - 7 * layout.scale), rgba(0.9f, 0.9f, 0.9f),
                    text);
    }
}

}  // namespace crownprep::gui

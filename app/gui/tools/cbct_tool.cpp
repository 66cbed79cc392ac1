// The CBCT tool (stages 2 and 3): axial, coronal and sagittal slice panes under the view and the
// same slices as planes in 3-D, with the scan (orange) and CT tooth (cyan) contours through the
// current registration; window/level; a click on a slice places the segmentation seed; volume
// rendering; segmentation of the tooth from the seed.
//
// [SECTION] State and actions
// [SECTION] Slices and contours
// [SECTION] Panel and panes
// [SECTION] Scene

#include <glm/gtc/type_ptr.hpp>
#include <imgui.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "app/gui/tools/tool.h"
#include "app/gui/tools/tool_ui.h"
#include "geometry/volume/volume_slice.h"

namespace crownprep::gui {

namespace {

using app::CtPoint;
using app::StageId;

struct WindowPreset {
    const char* name;
    float window, level;
};
constexpr WindowPreset kWindowPresets[] = {
    {"Teeth", 4000.0f, 1400.0f},
    {"Bone", 2500.0f, 500.0f},
    {"Soft tissue", 400.0f, 40.0f},
};

/// Grey-scale window/level: HU level ± window/2 -> black..white.
ImageRgba window_to_rgba(const geo::SliceImage& slice, float window, float level) {
    ImageRgba img;
    img.width = slice.width;
    img.height = slice.height;
    img.pixels.resize(slice.hu.size() * 4);
    const float lo = level - 0.5f * window, scale = 255.0f / std::max(window, 1.0f);
    for (std::size_t i = 0; i < slice.hu.size(); ++i) {
        const float g = std::clamp((static_cast<float>(slice.hu[i]) - lo) * scale, 0.0f, 255.0f);
        const auto b = static_cast<std::uint8_t>(g + 0.5f);
        img.pixels[4 * i + 0] = img.pixels[4 * i + 1] = img.pixels[4 * i + 2] = b;
        img.pixels[4 * i + 3] = 255;
    }
    return img;
}

int axis_from_name(const std::string& s) {
    return s == "axial" ? 0 : s == "coronal" ? 1 : s == "sagittal" ? 2 : -1;
}

/// A mesh's vertices in the volume's voxel coordinates, kept while mesh and placement stay.
struct VoxelMesh {
    const geo::TriMesh* mesh = nullptr;
    Eigen::Matrix4d transform = Eigen::Matrix4d::Zero();
    std::vector<Eigen::Vector3f> voxels;
    std::vector<std::array<std::uint32_t, 3>> triangles;
};

class CbctTool final : public Tool {
  public:
    // [SECTION] State and actions

    const char* key() const override { return "cbct"; }
    const char* label() const override { return "CBCT"; }
    const char* help() const override {
        return "Scroll the slices; a click on a slice places the segmentation seed.";
    }
    std::vector<ToolAction> actions() const override {
        return {{"segment", 0, 0, "", "segment the tooth from the seed"},
                {"slice", 2, 2, "axial|coronal|sagittal INDEX", "show slice INDEX"},
                {"slice-click", 3, 3, "AXIS U V", "a click at slice pixel (U, V): seed and crosshair"},
                {"window", 2, 2, "WINDOW LEVEL", "window/level in HU"},
                {"volume", 1, 2, "on|off [teeth|bone]", "volume rendering and its preset"}};
    }

    geo::Result<void> run_action(ToolContext& ctx, const std::string& name,
                                 const std::vector<std::string>& a) override {
        auto bad = [&](const std::string& why) {
            return geo::make_error(geo::ErrorCode::InvalidInput, name + ": " + why);
        };
        if (name == "segment") return ctx.run_stage(StageId::CtTooth, "Segmenting the tooth");
        if (name == "volume") {
            if (a[0] != "on" && a[0] != "off") return bad("expects on or off, then optionally teeth or bone");
            volume_render_ = a[0] == "on";
            if (a.size() > 1) {
                if (a[1] != "teeth" && a[1] != "bone") return bad("preset must be teeth or bone");
                volume_preset_ = a[1] == "bone" ? 1 : 0;
            }
            return {};
        }
        if (name == "window") {
            const double w = std::atof(a[0].c_str()), l = std::atof(a[1].c_str());
            if (!(w >= 1 && w <= 20000) || !std::isfinite(l)) return bad("expects WINDOW (1..20000) and LEVEL in HU");
            window_ = static_cast<float>(w);
            level_ = static_cast<float>(l);
            return {};
        }
        const auto volume = volume_of(ctx);
        if (!volume) return geo::make_error(geo::ErrorCode::NotFound, name + ": no CBCT is loaded");
        const int axis = axis_from_name(a[0]);
        if (axis < 0) return bad("axis must be axial, coronal or sagittal");
        if (name == "slice") {
            char* end = nullptr;
            const double i = std::strtod(a[1].c_str(), &end);
            if (*end || !std::isfinite(i)) return bad("expects a slice index");
            const int n = volume->dims[geo::fixed_index_of(geo::SliceAxis(axis))];
            slice_[axis] = std::clamp(static_cast<int>(i), 0, n - 1);
            return {};
        }
        if (name == "slice-click") {
            char* e1 = nullptr;
            char* e2 = nullptr;
            const double u = std::strtod(a[1].c_str(), &e1), v = std::strtod(a[2].c_str(), &e2);
            if (*e1 || *e2 || !std::isfinite(u) || !std::isfinite(v)) return bad("expects slice pixel coordinates U V");
            slice_click(ctx, axis, u, v);
            return {};
        }
        return Tool::run_action(ctx, name, a);
    }

    void activate(ToolContext& ctx) override {
        if (!ctx.plan().has(StageId::Registration)) ctx.state().queue(CommandKind::Fit, "@cbct");
    }

    void update(ToolContext& ctx) override {
        const auto volume = volume_of(ctx);
        if (volume.get() != volume_seen_) {
            volume_seen_ = volume.get();
            if (volume) {
                for (int a = 0; a < 3; ++a) slice_[a] = volume->dims[geo::fixed_index_of(geo::SliceAxis(a))] / 2;
                // Open the slices through the seed: the tooth is what the clinician came for.
                if (const auto& seed = ctx.plan().doc().picks.segmentation_seed) centre_on(*volume, seed->mm);
            }
        }
        if (volume && (ctx.state().active_tool == key() || ctx.state().active_tool == "register")) refresh(ctx, *volume);
    }

    void overlay(ToolContext& ctx) override { panes(ctx); }

    nlohmann::json state_json(const ToolContext& ctx) const override {
        const auto volume = volume_of(ctx);
        if (!volume) return nullptr;
        const auto& seed = ctx.plan().doc().picks.segmentation_seed;
        nlohmann::json scan = nlohmann::json::array(), tooth = nlohmann::json::array();
        for (int a = 0; a < 3; ++a) {
            scan.push_back(scan_contour_[a].size() / 2);
            tooth.push_back(tooth_contour_[a].size() / 2);
        }
        return {{"dims", {volume->dims[0], volume->dims[1], volume->dims[2]}},
                {"slice", {slice_[0], slice_[1], slice_[2]}},
                {"window", window_},
                {"level", level_},
                {"seed_mm", seed ? nlohmann::json{seed->mm.x(), seed->mm.y(), seed->mm.z()} : nlohmann::json(nullptr)},
                {"contour_segments", {{"scan", scan}, {"tooth", tooth}}}};
    }

    // [SECTION] Slices and contours

  private:
    static std::shared_ptr<const geo::Volume> volume_of(const ToolContext& ctx) {
        auto v = ctx.plan().output<app::VolumeOutput>();
        return v ? v->volume : nullptr;
    }

    void centre_on(const geo::Volume& v, const Eigen::Vector3d& p) {
        const Eigen::Vector3d ijk = v.patient_to_voxel(p);
        for (int a = 0; a < 3; ++a) {
            const int f = geo::fixed_index_of(geo::SliceAxis(a));
            slice_[a] = std::clamp(static_cast<int>(std::lround(ijk[f])), 0, v.dims[f] - 1);
        }
    }

    /// The CT tooth's current placement in the scene (the registration, or the replay's frame).
    static Eigen::Isometry3d ct_placement(const ToolContext& ctx) {
        if (const ViewObject* ct = ctx.state().find(kCtToothObject)) return ct->to_world;
        return ctx.state().ct_placement_override.value_or(ctx.plan().frames().ct_to_scan);
    }

    void slice_click(ToolContext& ctx, int axis, double u, double v) {
        const auto volume = volume_of(ctx);
        if (!volume) return;
        const auto [iu, iv] = geo::image_indices_of(geo::SliceAxis(axis));
        Eigen::Vector3d ijk;
        ijk[geo::fixed_index_of(geo::SliceAxis(axis))] = slice_[axis];
        ijk[iu] = u;
        ijk[iv] = v;
        for (int k = 0; k < 3; ++k) ijk[k] = std::clamp(ijk[k], 0.0, static_cast<double>(volume->dims[k] - 1));
        for (int other = 0; other < 3; ++other) {
            if (other == axis) continue;
            const int f = geo::fixed_index_of(geo::SliceAxis(other));
            slice_[other] = std::clamp(static_cast<int>(std::lround(ijk[f])), 0, volume->dims[f] - 1);
        }
        const CtPoint seed{volume->voxel_to_patient(ijk)};
        ctx.edit("place the segmentation seed", [&](app::Case& c) { c.picks.segmentation_seed = seed; });
        const double hu = volume->sample_hu(seed.mm);
        char buf[200];
        std::snprintf(buf, sizeof buf, "seed at (%.2f, %.2f, %.2f) mm, %.0f HU%s", seed.mm.x(), seed.mm.y(),
                      seed.mm.z(), hu,
                      hu < ctx.plan().doc().parameters.get(app::ParamId::IsoHu)
                          ? " (below the tooth threshold: it will snap to the nearest tooth voxel)"
                          : "");
        ctx.log().info(buf);
    }

    static void prepare_voxels(VoxelMesh& cache, const ViewObject* o, const Eigen::Isometry3d& to_patient,
                               const geo::VoxelGrid& grid) {
        if (!o || !o->mesh) {
            cache = {};
            return;
        }
        if (cache.mesh == o->mesh.get() && cache.transform.isApprox(to_patient.matrix(), 1e-12)) return;
        const geo::MeshArrays arrays = geo::to_arrays(*o->mesh);
        cache.mesh = o->mesh.get();
        cache.transform = to_patient.matrix();
        cache.voxels = geo::to_voxel_coordinates(arrays, to_patient, grid);
        cache.triangles = arrays.triangles;
    }

    void refresh(ToolContext& ctx, const geo::Volume& volume) {
        const geo::VoxelGrid grid = volume.grid();
        const Eigen::Isometry3d scan_to_ct = ct_placement(ctx).inverse();
        const bool registered = ctx.plan().has(StageId::Registration);
        if (overlay_scan_ && registered) prepare_voxels(scan_voxels_, ctx.state().find(kScanObject), scan_to_ct, grid);
        else scan_voxels_ = {};
        const ViewObject* tooth = ctx.state().find(kFusedObject);
        if (!tooth) tooth = ctx.state().find(kCtToothObject);
        if (overlay_tooth_ && tooth) prepare_voxels(tooth_voxels_, tooth, scan_to_ct * tooth->to_world, grid);
        else tooth_voxels_ = {};
        // Everything the images and contours depend on, in one key: redraw only when it changes.
        std::uint64_t k = app::hash_bytes(slice_.data(), sizeof slice_);
        k = app::hash_bytes(&window_, sizeof window_, k);
        k = app::hash_bytes(&level_, sizeof level_, k);
        const void* ptrs[3] = {&volume, scan_voxels_.mesh, tooth_voxels_.mesh};
        k = app::hash_bytes(ptrs, sizeof ptrs, k);
        k = app::hash_bytes(scan_voxels_.transform.data(), sizeof(double) * 16, k);
        k = app::hash_bytes(tooth_voxels_.transform.data(), sizeof(double) * 16, k);
        if (k == drawn_key_) return;
        drawn_key_ = k;
        ++revision_;
        for (int a = 0; a < 3; ++a) {
            const auto axis = geo::SliceAxis(a);
            const geo::SliceImage slice = geo::extract_slice(volume, axis, slice_[a]);
            images_[a] = window_to_rgba(slice, window_, level_);
            textures_[a] = ctx.images().texture("cbct-slice-" + std::to_string(a), images_[a], revision_);
            pixel_mm_u_[a] = static_cast<float>(slice.pixel_mm_u);
            pixel_mm_v_[a] = static_cast<float>(slice.pixel_mm_v);
            scan_contour_[a] = scan_voxels_.mesh ? geo::slice_contour(scan_voxels_.voxels, scan_voxels_.triangles, axis, slice_[a])
                                                 : std::vector<Eigen::Vector2f>{};
            tooth_contour_[a] = tooth_voxels_.mesh ? geo::slice_contour(tooth_voxels_.voxels, tooth_voxels_.triangles, axis, slice_[a])
                                                   : std::vector<Eigen::Vector2f>{};
        }
    }

    // [SECTION] Panel and panes

  public:
    void panel(ToolContext& ctx) override {
        const auto volume = volume_of(ctx);
        if (!volume) {
            ui::stage_line(ctx, StageId::Cbct);
            ui::hint("No CBCT in this case. Open a case whose inputs name a DICOM folder or a volume "
                     "file (the sample case has one).");
            return;
        }
        const auto& v = *volume;
        ImGui::Text("%d x %d x %d voxels, %.2f x %.2f x %.2f mm", v.dims[0], v.dims[1], v.dims[2],
                    v.spacing_mm.x(), v.spacing_mm.y(), v.spacing_mm.z());
        ImGui::TextUnformatted("Window");
        for (const auto& preset : kWindowPresets) {
            ImGui::SameLine();
            if (ImGui::SmallButton(preset.name)) {
                window_ = preset.window;
                level_ = preset.level;
            }
        }
        ImGui::SetNextItemWidth(-1);
        ImGui::DragFloat("##window", &window_, 10.0f, 1.0f, 8000.0f, "window %.0f HU");
        ImGui::SetNextItemWidth(-1);
        ImGui::DragFloat("##level", &level_, 10.0f, -1000.0f, 4000.0f, "level %.0f HU");
        ImGui::Checkbox("Slices in 3-D", &planes_in_3d_);
        ImGui::SameLine();
        ImGui::Checkbox("Panes", &show_panes_);
        if (ImGui::SmallButton("Frame the CBCT")) ctx.state().queue(CommandKind::Fit, "@cbct");
        ImGui::Checkbox("Volume", &volume_render_);
        if (volume_render_) {
            ImGui::SameLine();
            ImGui::SetNextItemWidth(110.0f * ImGui::GetFontSize() / 17.0f);
            const char* presets[] = {"Teeth", "Bone"};
            ImGui::Combo("##vr_preset", &volume_preset_, presets, 2);
            ImGui::SameLine();
            ImGui::SetNextItemWidth(-1);
            ImGui::SliderFloat("##vr_opacity", &volume_opacity_, 0.05f, 2.0f, "opacity %.2f");
        }
        ImGui::Checkbox("Scan contour", &overlay_scan_);
        ImGui::SameLine();
        ImGui::Checkbox("Tooth contour", &overlay_tooth_);
        ui::heading("SEGMENTATION");
        ui::parameter_slider(ctx, app::ParamId::IsoHu);
        ui::parameter_slider(ctx, app::ParamId::CtSmoothIterations);
        if (const auto& seed = ctx.plan().doc().picks.segmentation_seed)
            ImGui::Text("seed  %.2f, %.2f, %.2f mm", seed->mm.x(), seed->mm.y(), seed->mm.z());
        else
            ui::hint("Click on the tooth in a slice pane to place the seed (or segment from the "
                     "largest enamel component).");
        const bool from_file = !ctx.plan().doc().inputs.ct_mesh.empty();
        if (from_file) ui::hint("This case reads its CT tooth from inputs.ct_mesh.");
        if (ui::wide_button("Segment tooth from seed", !from_file && !ctx.stage_running(StageId::CtTooth)))
            (void)run_action(ctx, "segment", {});
        ui::stage_line(ctx, StageId::CtTooth);
        if (auto t = ctx.plan().output<app::CtToothOutput>())
            ImGui::TextDisabled("%zu triangles%s", t->tooth->n_faces(), t->pulp ? ", pulp found" : "");
    }

  private:
    void panes(ToolContext& ctx) {
        const auto volume = volume_of(ctx);
        const bool wanted = ctx.state().active_tool == key() || ctx.state().active_tool == "register";
        if (!volume || !show_panes_ || !wanted || !textures_[0] || !ImGui::GetCurrentContext()) return;
        auto rgba = [](float r, float g, float b, float a = 1.0f) { return ImGui::GetColorU32(ImVec4(r, g, b, a)); };
        const float scale = ImGui::GetFontSize() / 17.0f;
        const float margin = 12.0f * scale;
        const ImGuiViewport* vp = ImGui::GetMainViewport();
        const float left = vp->WorkPos.x + 372.0f * scale + 2 * margin;
        const float right = vp->WorkPos.x + vp->WorkSize.x - 340.0f * scale - 2 * margin;
        const float pane = std::min((right - left) / 3.0f - 10.0f * scale, 0.34f * vp->WorkSize.y);
        const float height = pane + ImGui::GetFrameHeightWithSpacing() * 2.2f;
        ImGui::SetNextWindowPos(ImVec2(left, vp->WorkPos.y + vp->WorkSize.y - 34.0f * scale - height - margin),
                                ImGuiCond_Always);
        ImGui::SetNextWindowSize(ImVec2(right - left, height), ImGuiCond_Always);
        ImGui::Begin("CBCT slices", nullptr,
                     ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoCollapse |
                         ImGuiWindowFlags_NoTitleBar | ImGuiWindowFlags_NoSavedSettings |
                         ImGuiWindowFlags_NoScrollbar | ImGuiWindowFlags_NoScrollWithMouse);
        const char* names[] = {"Axial", "Coronal", "Sagittal"};
        const ImU32 frame_colors[] = {rgba(0.35f, 0.85f, 0.55f), rgba(0.35f, 0.65f, 1.0f), rgba(1.0f, 0.7f, 0.3f)};
        ImGuiIO& io = ImGui::GetIO();
        for (int a = 0; a < 3; ++a) {
            if (a) ImGui::SameLine();
            ImGui::BeginGroup();
            ImGui::PushID(a);
            const int fixed = geo::fixed_index_of(geo::SliceAxis(a));
            const int n = volume->dims[fixed];
            ImGui::SetNextItemWidth(pane);
            char label[64];
            std::snprintf(label, sizeof label, "%s %%d / %d", names[a], n - 1);
            ImGui::SliderInt("##slice", &slice_[a], 0, n - 1, label);
            const int iw = images_[a].width, ih = images_[a].height;
            // Fit the slice in the square pane with its true aspect (anisotropic voxels).
            const float w_mm = iw * pixel_mm_u_[a], h_mm = ih * pixel_mm_v_[a];
            const float s = std::min(pane / std::max(w_mm, 1e-3f), pane / std::max(h_mm, 1e-3f));
            const ImVec2 size(w_mm * s, h_mm * s);
            const ImVec2 cursor = ImGui::GetCursorScreenPos();
            const ImVec2 origin(cursor.x + 0.5f * (pane - size.x), cursor.y + 0.5f * (pane - size.y));
            ImGui::InvisibleButton("##pane", ImVec2(pane, pane),
                                   ImGuiButtonFlags_MouseButtonLeft | ImGuiButtonFlags_MouseButtonRight);
            ImDrawList* dl = ImGui::GetWindowDrawList();
            dl->AddRectFilled(cursor, ImVec2(cursor.x + pane, cursor.y + pane), rgba(0, 0, 0));
            // Row 0 of the texture is v = 0; slices whose v runs along the feet-head axis show head up.
            const bool flip_v = a != 0;
            dl->AddImage(reinterpret_cast<ImTextureID>(static_cast<std::intptr_t>(textures_[a])), origin,
                         ImVec2(origin.x + size.x, origin.y + size.y), ImVec2(0, flip_v ? 1.0f : 0.0f),
                         ImVec2(1, flip_v ? 0.0f : 1.0f));
            const float px_u = size.x / std::max(iw, 1), px_v = size.y / std::max(ih, 1);
            auto to_screen = [&](float u, float v) {
                const float y = flip_v ? (ih - 0.5f - v) : (v + 0.5f);
                return ImVec2(origin.x + (u + 0.5f) * px_u, origin.y + y * px_v);
            };
            dl->PushClipRect(origin, ImVec2(origin.x + size.x, origin.y + size.y), true);
            const auto [iu, iv] = geo::image_indices_of(geo::SliceAxis(a));
            for (int other = 0; other < 3; ++other) {
                if (other == a) continue;
                const int f = geo::fixed_index_of(geo::SliceAxis(other));
                const float at = static_cast<float>(slice_[other]);
                if (f == iu) dl->AddLine(to_screen(at, -0.5f), to_screen(at, ih - 0.5f), frame_colors[other] & 0x80FFFFFF);
                if (f == iv) dl->AddLine(to_screen(-0.5f, at), to_screen(iw - 0.5f, at), frame_colors[other] & 0x80FFFFFF);
            }
            const float thick = 1.6f * scale;
            for (std::size_t i = 0; i + 1 < scan_contour_[a].size(); i += 2)
                dl->AddLine(to_screen(scan_contour_[a][i].x(), scan_contour_[a][i].y()),
                            to_screen(scan_contour_[a][i + 1].x(), scan_contour_[a][i + 1].y()),
                            rgba(1.0f, 0.62f, 0.2f), thick);
            for (std::size_t i = 0; i + 1 < tooth_contour_[a].size(); i += 2)
                dl->AddLine(to_screen(tooth_contour_[a][i].x(), tooth_contour_[a][i].y()),
                            to_screen(tooth_contour_[a][i + 1].x(), tooth_contour_[a][i + 1].y()),
                            rgba(0.3f, 0.9f, 1.0f), thick);
            if (const auto& seed = ctx.plan().doc().picks.segmentation_seed) {
                const Eigen::Vector3d ijk = volume->patient_to_voxel(seed->mm);
                if (std::abs(ijk[fixed] - slice_[a]) < 1.5)
                    dl->AddCircle(to_screen(float(ijk[iu]), float(ijk[iv])), 5.0f * scale, rgba(0.3f, 1.0f, 0.5f), 16, 2.0f);
            }
            dl->PopClipRect();
            dl->AddRect(cursor, ImVec2(cursor.x + pane, cursor.y + pane), frame_colors[a], 3.0f);
            if (ImGui::IsItemHovered()) {
                if (io.MouseWheel != 0.0f) slice_[a] = std::clamp(slice_[a] + (io.MouseWheel > 0 ? 1 : -1), 0, n - 1);
                const float u = (io.MousePos.x - origin.x) / px_u - 0.5f;
                const float yv = (io.MousePos.y - origin.y) / px_v;
                const float v = flip_v ? ih - 0.5f - yv : yv - 0.5f;
                if (u >= -0.5f && v >= -0.5f && u < iw - 0.5f && v < ih - 0.5f) {
                    std::array<int, 3> ijk{};
                    ijk[fixed] = slice_[a];
                    ijk[iu] = std::clamp(static_cast<int>(std::lround(u)), 0, iw - 1);
                    ijk[iv] = std::clamp(static_cast<int>(std::lround(v)), 0, ih - 1);
                    ImGui::SetTooltip("%d HU  (voxel %d, %d, %d)\nclick: seed + cross  wheel: scroll  right-drag: window/level",
                                      volume->at(ijk[0], ijk[1], ijk[2]), ijk[0], ijk[1], ijk[2]);
                    if (ImGui::IsItemClicked(ImGuiMouseButton_Left)) slice_click(ctx, a, u, v);
                }
                if (ImGui::IsMouseDragging(ImGuiMouseButton_Right) && (io.MouseDelta.x != 0 || io.MouseDelta.y != 0)) {
                    window_ = std::clamp(window_ + 8.0f * io.MouseDelta.x, 1.0f, 8000.0f);
                    level_ = std::clamp(level_ - 8.0f * io.MouseDelta.y, -1000.0f, 4000.0f);
                }
            }
            ImGui::PopID();
            ImGui::EndGroup();
        }
        ImGui::TextColored(ImVec4(1.0f, 0.62f, 0.2f, 1), "- scan");
        ImGui::SameLine();
        ImGui::TextColored(ImVec4(0.3f, 0.9f, 1.0f, 1), "- CT tooth");
        ImGui::SameLine();
        if (!ctx.plan().has(StageId::Registration))
            ImGui::TextDisabled("  (scan contour appears once the CT is registered to the scan)");
        else
            ImGui::TextDisabled("  W %.0f  L %.0f HU", window_, level_);
        ImGui::End();
    }

    // [SECTION] Scene

  public:
    void add_to_scene(const ToolContext& ctx, render::RenderScene& scene, float r) const override {
        const auto volume = volume_of(ctx);
        const bool wanted = ctx.state().active_tool == key() || ctx.state().active_tool == "register";
        if (!volume || !wanted) return;
        const Eigen::Isometry3d T = ct_placement(ctx);
        if (volume_render_) {
            glm::ivec3 dims(0);
            int stride = 1;
            const unsigned tex = const_cast<ToolContext&>(ctx).images().volume_texture(*volume, dims, stride);
            if (tex) {
                // Texture coordinate t <-> sampled voxel t·n - ½ <-> voxel s·(t·n - ½).
                Eigen::Matrix4d tex_to_voxel = Eigen::Matrix4d::Identity();
                for (int a = 0; a < 3; ++a) {
                    tex_to_voxel(a, a) = stride * dims[a];
                    tex_to_voxel(a, 3) = -0.5 * stride;
                }
                const Eigen::Matrix4d m = T.matrix() * volume->grid().voxel_to_patient_matrix() * tex_to_voxel;
                render::VolumeView view;
                view.texture = tex;
                view.texture_to_world = glm::mat4(glm::make_mat4(Eigen::Matrix4f(m.cast<float>()).data()));
                view.dims = dims;
                view.preset = static_cast<render::VolumePreset>(volume_preset_);
                view.opacity = volume_opacity_;
                scene.volume = view;
            }
        }
        if (planes_in_3d_) {
            const geo::VoxelGrid grid = volume->grid();
            const glm::vec4 frame_colors[3] = {{0.35f, 0.85f, 0.55f, 1}, {0.35f, 0.65f, 1.0f, 1}, {1.0f, 0.7f, 0.3f, 1}};
            for (int a = 0; a < 3; ++a) {
                if (!textures_[a]) continue;
                render::ImagePlane plane;
                const auto corners = geo::slice_corners(grid, geo::SliceAxis(a), slice_[a]);
                for (int c = 0; c < 4; ++c) plane.corners[c] = ui::to_glm(T * corners[c]);
                plane.texture = textures_[a];
                plane.opacity = 0.85f;
                plane.frame_color = frame_colors[a];
                scene.planes.push_back(plane);
            }
        }
        if (const auto& seed = ctx.plan().doc().picks.segmentation_seed)
            scene.markers.push_back({ui::to_glm(T * seed->mm), 0.8f * r, glm::vec3(0.3f, 1.0f, 0.5f), true});
    }

  private:
    std::array<int, 3> slice_{0, 0, 0};
    float window_ = 4000.0f, level_ = 1400.0f;
    bool planes_in_3d_ = true, overlay_scan_ = true, overlay_tooth_ = true, show_panes_ = true;
    bool volume_render_ = false;
    int volume_preset_ = 0;
    float volume_opacity_ = 1.0f;
    const geo::Volume* volume_seen_ = nullptr;
    std::array<ImageRgba, 3> images_;
    std::array<unsigned, 3> textures_{0, 0, 0};
    std::array<float, 3> pixel_mm_u_{1, 1, 1}, pixel_mm_v_{1, 1, 1};
    std::array<std::vector<Eigen::Vector2f>, 3> scan_contour_, tooth_contour_;
    VoxelMesh scan_voxels_, tooth_voxels_;
    std::uint64_t drawn_key_ = 0, revision_ = 0;
};

}  // namespace

std::unique_ptr<Tool> make_cbct_tool() { return std::make_unique<CbctTool>(); }

}  // namespace crownprep::gui

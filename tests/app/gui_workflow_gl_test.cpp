// The planning tools driven through the real window (`crownprep gui --script`) on a generated
// sample case: CBCT slices and a seed clicked on a slice, live margin editing (drag, delete,
// insert, cut), and registration → fusion → long axis, checked against the case's ground truth.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include <cstdlib>
#include <fstream>
#include <sstream>

#include "fixtures/fixtures.h"
#include "geometry/volume/dicom_series.h"

namespace crownprep {
namespace {

namespace fs = std::filesystem;

int run(const std::string& cmd) {
    int rc = std::system(cmd.c_str());
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

Eigen::Vector3d vec3(const nlohmann::json& j) {
    return {j[0].get<double>(), j[1].get<double>(), j[2].get<double>()};
}

Eigen::Isometry3d matrix(const nlohmann::json& j) {
    Eigen::Matrix4d m;
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) m(r, c) = j[r][c].get<double>();
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.linear() = m.topLeftCorner<3, 3>();
    t.translation() = m.topRightCorner<3, 1>();
    return t;
}

class GuiWorkflowTest : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        if (!std::getenv("DISPLAY") && !std::getenv("WAYLAND_DISPLAY")) return;
        // The sample case the test fixture made, copied: the window saves into it.
        case_dir = new fs::path(fixtures::copy_of_sample_case("gui_workflow"));
        std::ifstream in(*case_dir / "truth.json");
        truth = new nlohmann::json(nlohmann::json::parse(in));
    }
    static void TearDownTestSuite() {
        delete case_dir;
        delete truth;
        case_dir = nullptr;
        truth = nullptr;
    }
    void SetUp() override {
        if (!std::getenv("DISPLAY") && !std::getenv("WAYLAND_DISPLAY"))
            GTEST_SKIP() << "no display: run under xvfb-run -a -s \"-screen 0 1600x1000x24\"";
        ASSERT_NE(case_dir, nullptr);
    }
    /// Runs `body` after opening the case; returns the states written by `state NAME` lines.
    void run_script(const std::string& name, const std::string& body, int expected_exit = 0,
                    const fs::path& case_file = {}) {
        const fs::path dir = case_dir->parent_path();
        const fs::path script = dir / (name + ".txt"), log = dir / (name + ".log");
        std::ofstream(script) << "size 1600 1000\nopen "
                              << (case_file.empty() ? *case_dir / "case.json" : case_file).string()
                              << "\n"
                              << body << "quit\n";
        EXPECT_EQ(run("timeout 300 " + std::string(CROWNPREP_BINARY) + " gui --script " +
                      script.string() + " > " + log.string() + " 2>&1"),
                  expected_exit)
            << "see " << log;
    }
    nlohmann::json state(const std::string& name) {
        std::ifstream in(case_dir->parent_path() / (name + ".json"));
        EXPECT_TRUE(in) << name << ".json not written";
        return in ? nlohmann::json::parse(in) : nlohmann::json::object();
    }
    std::string state_path(const std::string& name) {
        return (case_dir->parent_path() / (name + ".json")).string();
    }

    static fs::path* case_dir;
    static nlohmann::json* truth;
};

fs::path* GuiWorkflowTest::case_dir = nullptr;
nlohmann::json* GuiWorkflowTest::truth = nullptr;

TEST_F(GuiWorkflowTest, SlicePanesFollowAClickAndSegmentTheToothFromIt) {
    auto volume = geo::read_dicom_series(*case_dir / "cbct");
    ASSERT_TRUE(volume) << volume.error().message;
    std::ifstream in(*case_dir / "case.json");
    const nlohmann::json c = nlohmann::json::parse(in);
    const Eigen::Vector3d seed = vec3(c["picks"]["segmentation_seed"]);
    const Eigen::Vector3d ijk = volume->patient_to_voxel(seed);
    std::ostringstream body;
    body << "tool cbct\nslice axial " << std::lround(ijk.z()) << "\n"
         << "slice-click axial " << ijk.x() << " " << ijk.y() << "\n"
         << "window 2500 500\nwait 2\n"
         << "state " << state_path("cbct0") << "\n"
         << "action segment\nwait 2\n"
         << "state " << state_path("cbct1") << "\n";
    run_script("cbct", body.str());
    const auto s0 = state("cbct0");
    ASSERT_FALSE(s0["cbct"].is_null());
    // The seed clicked on a slice is the case's segmentation seed, in the CT frame.
    EXPECT_EQ(s0["undo_label"], "place the segmentation seed");
    EXPECT_EQ(s0["cbct"]["dims"][0].get<int>(), volume->dims[0]);
    // The click moved the coronal (j) and sagittal (i) slices through the clicked voxel.
    EXPECT_EQ(s0["cbct"]["slice"][1].get<long>(), std::lround(ijk.y()));
    EXPECT_EQ(s0["cbct"]["slice"][2].get<long>(), std::lround(ijk.x()));
    EXPECT_LT((vec3(s0["cbct"]["seed_mm"]) - seed).norm(), volume->spacing_mm.z());
    EXPECT_EQ(s0["cbct"]["window"].get<double>(), 2500.0);
    // Before registration there is no scan contour (it would be in the wrong place).
    EXPECT_EQ(s0["cbct"]["contour_segments"]["scan"][0].get<int>(), 0);

    const auto s1 = state("cbct1");
    bool has_tooth = false;
    for (const auto& o : s1["objects"])
        if (o["name"] == "CT tooth") has_tooth = o["triangles"].get<int>() > 1000;
    EXPECT_TRUE(has_tooth) << "segmentation did not add the CT tooth";
    for (int a = 0; a < 3; ++a)
        EXPECT_GT(s1["cbct"]["contour_segments"]["tooth"][a].get<int>(), 50) << "pane " << a;
    EXPECT_TRUE(s1["errors"].empty()) << s1["errors"].dump();
}

TEST_F(GuiWorkflowTest, MarginIsEditedLiveAndCut) {
    const std::string look = "tool margin\nview buccal\norbit 0 -20\nfit\nwait 2\n";
    run_script("margin0", look + "state " + state_path("margin0") + "\n");
    const auto s0 = state("margin0");
    ASSERT_TRUE(s0["margin"]["ready"].get<bool>());
    ASSERT_EQ(s0["margin"]["picks"].size(), 8u);
    const auto px = s0["margin"]["picks_px"];
    std::vector<Eigen::Vector3d> truth_margin;
    for (const auto& p : (*truth)["margin"]) truth_margin.push_back(vec3(p));
    auto mean_deviation = [&](const nlohmann::json& loop) {
        double sum = 0;
        for (const auto& p : loop)
            sum += fixtures::distance_to_closed_polyline(vec3(p), truth_margin);
        return sum / static_cast<double>(std::max<std::size_t>(loop.size(), 1));
    };
    EXPECT_LT(mean_deviation(s0["margin"]["loop"]), 0.05);

    // Drag pick 1 a few pixels, delete pick 3 (right-click), insert one between picks 1 and 2.
    const double x0 = px[0][0].get<double>(), y0 = px[0][1].get<double>();
    const double x2 = px[2][0].get<double>(), y2 = px[2][1].get<double>();
    const double xm = 0.5 * (px[0][0].get<double>() + px[1][0].get<double>());
    const double ym = 0.5 * (px[0][1].get<double>() + px[1][1].get<double>());
    std::ostringstream body;
    body << look << "drag " << x0 << " " << y0 << " " << x0 - 10 << " " << y0 - 4 << "\n"
         << "state " << state_path("margin1") << "\n"
         << "right-click " << x2 << " " << y2 << "\n"
         << "state " << state_path("margin2") << "\n"
         << "pick " << xm << " " << ym << "\n"
         << "state " << state_path("margin3") << "\n"
         << "action cut\nwait 2\n"
         << "state " << state_path("margin4") << "\n";
    run_script("margin", body.str());
    const auto s1 = state("margin1"), s2 = state("margin2"), s3 = state("margin3"),
               s4 = state("margin4");
    EXPECT_GT((vec3(s1["margin"]["picks"][0]) - vec3(s0["margin"]["picks"][0])).norm(), 0.05)
        << "the drag moved nothing";
    EXPECT_EQ(s2["margin"]["picks"].size(), 7u);
    EXPECT_EQ(s3["margin"]["picks"].size(), 8u);
    for (const auto* s : {&s1, &s2, &s3}) {
        EXPECT_EQ((*s)["margin"]["error"], "");
        EXPECT_GT((*s)["margin"]["loop"].size(), 100u);
        // Editing by a few pixels keeps the loop on the crease.
        EXPECT_LT(mean_deviation((*s)["margin"]["loop"]), 0.06);
        EXPECT_LT((*s)["margin"]["update_ms"].get<double>(), 100.0);
    }
    std::map<std::string, int> faces;
    for (const auto& o : s4["objects"]) faces[o["name"]] = o["triangles"].get<int>();
    EXPECT_GT(faces["scan crown"], 1000);
    EXPECT_GT(faces["gingiva"], 1000);
}

TEST_F(GuiWorkflowTest, RegistrationFusionAndAxisAgainstTheTruth) {
    std::ostringstream body;
    body << "tool cbct\naction segment\ntool margin\nwait 1\naction cut\n"
         << "tool register\naction register\n"
         << "state " << state_path("reg") << "\n"
         << "action fuse\nwait 2\n"
         << "state " << state_path("fuse") << "\n"
         << "tool axis\naction axis\nwait 1\n"
         << "state " << state_path("axis") << "\n";
    run_script("pipeline", body.str());
    const auto reg = state("reg"), fuse = state("fuse"), axis = state("axis");
    ASSERT_TRUE(reg["registration"]["registered"].get<bool>());
    EXPECT_FALSE(reg["registration"]["animating"].get<bool>())
        << "scripts wait for the ICP playback";
    const Eigen::Isometry3d truth_t = matrix((*truth)["ct_to_scan"]);
    const Eigen::Isometry3d found = matrix(reg["registration"]["ct_to_scan"]);
    const Eigen::Isometry3d error = truth_t.inverse() * found;
    const double angle_deg = Eigen::AngleAxisd(error.linear()).angle() * 180.0 / M_PI;
    // Translation error where it matters: at the tooth (the CEJ centre, the truth axis origin in
    // the scan frame), not at the CT frame's origin ~70 mm away.
    const Eigen::Vector3d cej = vec3((*truth)["axis"]["origin"]);
    const double at_tooth_mm = (found * (truth_t.inverse() * cej) - cej).norm();
    std::printf(
        "[gui] registration vs truth: %.3f deg, %.4f mm at the CEJ centre; ICP %d "
        "iterations RMS %.4f mm\n",
        angle_deg, at_tooth_mm, reg["registration"]["iterations"].get<int>(),
        reg["registration"]["icp_rms_mm"].get<double>());
    EXPECT_LT(angle_deg, 0.05);
    EXPECT_LT(at_tooth_mm, 0.02);
    for (int a = 0; a < 3; ++a)
        EXPECT_GT(reg["cbct"]["contour_segments"]["scan"][a].get<int>(), 10) << "pane " << a;
    EXPECT_EQ(reg["registration"]["deviation_object"], "CT tooth");
    EXPECT_GT(reg["registration"]["deviation_vertices"].get<int>(), 500);

    EXPECT_EQ(fuse["registration"]["deviation_object"], "fused tooth");
    std::printf("[gui] fused crown vs scan crown: mean %.4f mm\n",
                fuse["registration"]["deviation_mean_mm"].get<double>());
    EXPECT_LT(fuse["registration"]["deviation_mean_mm"].get<double>(), 0.02);

    ASSERT_TRUE(axis["axis"]["has_axis"].get<bool>());
    EXPECT_EQ(axis["axis"]["object"], "fused tooth");
    // One centre per geodesic layer (the axis_layers parameter).
    EXPECT_EQ(axis["axis"]["centres"].get<int>(), axis["axis"]["layers"].get<int>());
    std::printf("[gui] axis vs truth: %.2f deg\n",
                axis["axis"]["angle_to_truth_deg"].get<double>());
    EXPECT_GE(axis["axis"]["angle_to_truth_deg"].get<double>(), 0.0);
    EXPECT_LT(axis["axis"]["angle_to_truth_deg"].get<double>(), 1.0);
    EXPECT_TRUE(axis["errors"].empty()) << axis["errors"].dump();
}

}  // namespace
}  // namespace crownprep

namespace crownprep {
namespace {

TEST_F(GuiWorkflowTest, SavedInTheWindowReopensTheSameAndRunReplaysIt) {
    const fs::path copy = fixtures::copy_of_sample_case("gui_save");
    const std::string s0 = state_path("save0"), s1 = state_path("save1");
    std::ostringstream body;
    body << "set axis_layers 12\nset convergence_deg 8\n"
         << "tool cbct\naction segment\ntool margin\nwait 1\naction cut\n"
         << "tool register\naction register\naction fuse\nwait 1\n"
         << "tool axis\naction axis\nwait 1\norbit 30 10\nvisible gingiva 0\n"
         << "save\nwait 1\nstate " << s0 << "\n";
    run_script("save", body.str(), 0, copy / "case.json");
    run_script("reopen", "wait 3\nstate " + s1 + "\n", 0, copy / "case.json");
    const auto a = state("save0"), b = state("save1");
    EXPECT_FALSE(a["modified"].get<bool>()) << "saved: no unsaved changes";
    EXPECT_FALSE(b["modified"].get<bool>());
    EXPECT_EQ(b["tool"], "axis");
    EXPECT_EQ(b["parameters"]["axis_layers"], 12);
    EXPECT_EQ(b["parameters"]["convergence_deg"], 8.0);
    EXPECT_EQ(b["margin"]["picks"], a["margin"]["picks"]);
    EXPECT_EQ(b["registration"]["ct_to_scan"], a["registration"]["ct_to_scan"]);
    EXPECT_EQ(b["axis"]["direction"], a["axis"]["direction"]);
    for (const char* st : {"registration", "fusion", "axis", "clinical_crown", "scan_crown"})
        EXPECT_EQ(b["stages"][st]["status"], "current") << st << " after reopening";
    for (int k = 0; k < 3; ++k) {
        EXPECT_NEAR(b["camera"]["eye_mm"][k].get<double>(), a["camera"]["eye_mm"][k].get<double>(),
                    1e-3);
        EXPECT_NEAR(b["camera"]["target_mm"][k].get<double>(),
                    a["camera"]["target_mm"][k].get<double>(), 1e-3);
    }
    for (const auto& o : b["objects"]) {
        if (o["name"] == "gingiva") {
            EXPECT_FALSE(o["visible"].get<bool>());
        }
    }
    // `crownprep run` on the case the window saved gives the same results.
    const fs::path replay = copy.parent_path() / "replay";
    ASSERT_EQ(run("timeout 300 " + std::string(CROWNPREP_BINARY) + " run " +
                  (copy / "case.json").string() + " --out " + replay.string() +
                  " --force --quiet --until clinical_crown > /dev/null 2>&1"),
              0);
    auto bytes = [](const fs::path& p) {
        std::ifstream in(p, std::ios::binary);
        return std::string((std::istreambuf_iterator<char>(in)), {});
    };
    for (const char* f : {"ct_tooth.stl", "margin.json", "scan_crown.stl", "ct_to_scan.json",
                          "fused_tooth.stl", "axis.json", "clinical_crown.stl", "root.stl"})
        EXPECT_TRUE(bytes(copy / "out" / f) == bytes(replay / f))
            << f << ": the window and run disagree";
}

// The Laser panel: plan, then the animated robot. The simulation steps on a worker while the
// window draws; a jump forward, a scrub back (a fresh simulator) and the end (the result against
// the design) must each leave the state the job clock says.
TEST_F(GuiWorkflowTest, LaserPathPlannedAndTheAblationAnimated) {
    const fs::path dir = case_dir->parent_path();
    std::ostringstream body;
    body << "tool cbct\naction segment\ntool margin\nwait 1\naction cut\n"
         << "tool register\naction register\naction fuse\ntool axis\naction axis\n"
         << "tool design\naction design\ntool laser\naction laser\n"
         << "state " << state_path("laser_planned") << "\n"
         << "animate-to 0.4\nfit\nwait 1\nstate " << state_path("laser_mid") << "\n"
         << "screenshot-window " << (dir / "laser_mid.png").string() << "\n"
         << "animate-to 0.2\nstate " << state_path("laser_back") << "\n"
         << "animate 600\nstate " << state_path("laser_played") << "\n"
         << "animate-to 1\nwait 1\nstate " << state_path("laser_end") << "\n"
         << "screenshot-window " << (dir / "laser_end.png").string() << "\n";
    run_script("laser", body.str());
    const auto planned = state("laser_planned"), mid = state("laser_mid"),
               back = state("laser_back"), end = state("laser_end");
    ASSERT_TRUE(planned["laser"]["has_path"].get<bool>()) << planned["errors"].dump();
    const double job_s = planned["laser"]["time_s"].get<double>();
    const int layers = planned["laser"]["layers"].get<int>();
    std::printf("[gui] laser job %.1f min, %d layers\n", job_s / 60.0, layers);
    EXPECT_GT(job_s, 60.0);
    EXPECT_GT(layers, 10);

    ASSERT_TRUE(mid["laser"]["animating"].get<bool>());
    EXPECT_NEAR(mid["laser"]["job_time_s"].get<double>(), 0.4 * job_s, 1e-6 * job_s)
        << "the simulation is where the clock is once the script goes on";
    const double f_mid = mid["laser"]["fraction_removed"].get<double>();
    EXPECT_GT(f_mid, 0.1);
    EXPECT_LT(f_mid, 0.9);
    EXPECT_GT(mid["laser"]["bricks"].get<int>(), 50) << "the tooth drawn as bricks";
    EXPECT_FALSE(mid["laser"]["finished"].get<bool>());
    EXPECT_GT(mid["laser"]["layer"].get<int>(), 0);

    EXPECT_NEAR(back["laser"]["job_time_s"].get<double>(), 0.2 * job_s, 1e-6 * job_s);
    const double f_back = back["laser"]["fraction_removed"].get<double>();
    EXPECT_LT(f_back, f_mid) << "scrubbing back restores material (a fresh simulation)";
    EXPECT_GT(f_back, 0.0);
    EXPECT_LE(back["laser"]["layer"].get<int>(), mid["laser"]["layer"].get<int>());

    // Played at 600x (the job in ~3.4 s) from the start to the end: the window's frames while
    // the worker simulates.
    const auto played = state("laser_played");
    ASSERT_TRUE(played["laser"].contains("frame_update"));
    const auto& fu = played["laser"]["frame_update"];
    std::printf(
        "[gui] playing at 600x: %d frames, %d simulation steps; the animation's share of "
        "a frame: median %.3f ms, max %.3f ms\n",
        fu["frames"].get<int>(), fu["steps"].get<int>(), fu["median_ms"].get<double>(),
        fu["max_ms"].get<double>());
    EXPECT_GT(fu["steps"].get<int>(), 1) << "the simulation followed the playback in steps";
    EXPECT_TRUE(played["laser"]["finished"].get<bool>()) << "a script waits for the playback";

    ASSERT_TRUE(end["laser"]["finished"].get<bool>()) << end["errors"].dump();
    EXPECT_NEAR(end["laser"]["fraction_removed"].get<double>(), 1.0, 0.05);
    ASSERT_TRUE(end["laser"].contains("residual_max_mm"));
    std::printf("[gui] animated result: residual max %.3f mm, over-ablation max %.3f mm\n",
                end["laser"]["residual_max_mm"].get<double>(),
                end["laser"]["over_ablation_max_mm"].get<double>());
    EXPECT_LT(end["laser"]["over_ablation_max_mm"].get<double>(), 0.5);
    // The floors' shares beyond the tolerances (measured 1.5 % and 2.1 %, as LaserStages).
    EXPECT_LT(end["laser"]["floors_residual_beyond"].get<double>(), 0.025);
    EXPECT_LT(end["laser"]["floors_over_beyond"].get<double>(), 0.035);
    EXPECT_TRUE(end["errors"].empty()) << end["errors"].dump();
    EXPECT_GT(fs::file_size(dir / "laser_mid.png"), 10000u);
    EXPECT_GT(fs::file_size(dir / "laser_end.png"), 10000u);
}

TEST_F(GuiWorkflowTest, UndoAndRedoInTheWindow) {
    const std::string look = "tool margin\nview buccal\norbit 0 -20\nfit\nwait 2\n";
    run_script("undo0", look + "state " + state_path("undo0") + "\n");
    const auto s0 = state("undo0");
    const auto px = s0["margin"]["picks_px"];
    ASSERT_GE(px.size(), 3u);
    std::ostringstream body;
    body << look << "drag " << px[0][0] << " " << px[0][1] << " " << px[0][0].get<double>() - 12
         << " " << px[0][1].get<double>() - 5 << "\n"
         << "set shoulder_width_mm 0.5\n"
         << "state " << state_path("undo1") << "\nundo\nstate " << state_path("undo2") << "\nundo\n"
         << "state " << state_path("undo3") << "\nredo\nredo\nstate " << state_path("undo4")
         << "\n";
    run_script("undo", body.str());
    const auto s1 = state("undo1"), s2 = state("undo2"), s3 = state("undo3"), s4 = state("undo4");
    EXPECT_NE(s1["margin"]["picks"], s0["margin"]["picks"]) << "the drag moved nothing";
    EXPECT_EQ(s1["parameters"]["shoulder_width_mm"], 0.5);
    EXPECT_EQ(s2["parameters"]["shoulder_width_mm"], 1.0);
    EXPECT_EQ(s2["margin"]["picks"], s1["margin"]["picks"]);
    EXPECT_EQ(s3["margin"]["picks"], s0["margin"]["picks"]) << "undo goes back to the exact picks";
    EXPECT_EQ(s4["margin"]["picks"], s1["margin"]["picks"]);
    EXPECT_EQ(s4["parameters"]["shoulder_width_mm"], 0.5);
    EXPECT_TRUE(s1["modified"].get<bool>());
    EXPECT_FALSE(s3["modified"].get<bool>()) << "undone back to the opened case: nothing to save";
}

}  // namespace
}  // namespace crownprep

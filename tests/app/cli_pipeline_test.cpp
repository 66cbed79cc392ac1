// The pipeline subcommands `register`, `fuse`, `margin` and `axis`, run as a user runs them on the
// built-in sample case and checked against its ground truth (truth.json, tooth_truth.stl); and
// each one's answer to bad input: a non-zero exit, a message that says what is wrong, no output.
//
// ctest runs every test in its own process, so the sample case and the outputs of the slow steps
// (reconstruct, margin, register, fuse, axis) are made once by the crownprep binary and kept in
// the build tree (CROWNPREP_TEST_CACHE_DIR), stamped with the binary's size and time: a rebuilt
// binary makes them again. A file lock keeps parallel ctest jobs from making them twice.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fcntl.h>
#include <fstream>
#include <functional>
#include <limits>
#include <numbers>
#include <sstream>
#include <sys/file.h>
#include <unistd.h>

#include "app/case/case_file.h"
#include "app/run_crownprep.h"
#include "fixtures/fixtures.h"
#include "geometry/core/mesh_info.h"
#include "geometry/io/mesh_io.h"
#include "geometry/registration/align_landmarks.h"
#include "geometry/spatial/bvh.h"

namespace fs = std::filesystem;
namespace geo = crownprep::geo;
using crownprep::clitest::run_crownprep;
using crownprep::clitest::sh_quote;
using Eigen::Isometry3d;
using Eigen::Vector3d;

namespace {

std::string read_text(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), {});
}

Vector3d vec(const nlohmann::json& j) {
    return {j.at(0).get<double>(), j.at(1).get<double>(), j.at(2).get<double>()};
}

Isometry3d isometry(const nlohmann::json& rows) {
    Eigen::Matrix4d m;
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) m(r, c) = rows.at(r).at(c).get<double>();
    return Isometry3d(m);
}

/// The points (mm) of typed case picks.
template <class P>
std::vector<Vector3d> mm_of(const std::vector<P>& pts) {
    std::vector<Vector3d> out;
    for (const auto& p : pts) out.push_back(p.mm);
    return out;
}

/// "x,y,z;x,y,z;..." at full precision.
std::string points_arg(const std::vector<Vector3d>& pts) {
    std::string s;
    char buf[96];
    for (const auto& p : pts) {
        std::snprintf(buf, sizeof buf, "%s%.17g,%.17g,%.17g", s.empty() ? "" : ";", p.x(), p.y(),
                      p.z());
        s += buf;
    }
    return s;
}

double rotation_error_deg(const Isometry3d& a, const Isometry3d& b) {
    const Eigen::AngleAxisd d(a.linear() * b.linear().transpose());
    return std::abs(d.angle()) * 180.0 / std::numbers::pi;
}

double loop_length(const std::vector<Vector3d>& loop) {
    double l = 0;
    for (std::size_t i = 0; i < loop.size(); ++i)
        l += (loop[(i + 1) % loop.size()] - loop[i]).norm();
    return l;
}

std::vector<Vector3d> boundary_points(const geo::TriMesh& m) {
    std::vector<Vector3d> out;
    for (auto v : m.vertices())
        if (m.is_boundary(v)) out.push_back(geo::to_eigen(m.point(v)));
    return out;
}

geo::TriMesh transformed(geo::TriMesh m, const Isometry3d& T) {
    for (auto v : m.vertices()) m.set_point(v, geo::to_point(T * geo::to_eigen(m.point(v))));
    m.update_normals();
    return m;
}

/// Outputs of crownprep runs shared by every test process (see the file comment).
class StepCache {
  public:
    /// The folder of step `name`, made by `make(folder)` (which returns "" or what went wrong)
    /// unless one finished with the same `recipe` (e.g. the command line) is there. Empty path on
    /// failure, with the reason in `error`.
    fs::path step(const std::string& name, const std::string& recipe,
                  const std::function<std::string(const fs::path&)>& make, std::string& error) {
        const Lock lock(root_ / ".lock");
        refresh_stamp();
        const fs::path dir = root_ / name;
        if (fs::exists(dir / ".done") && read_text(dir / ".done") == recipe) return dir;
        fs::remove_all(dir);
        fs::create_directories(dir);
        error = make(dir);
        if (!error.empty()) {
            fs::remove_all(dir);
            return {};
        }
        std::ofstream(dir / ".done") << recipe;
        return dir;
    }

    static StepCache& instance() {
        static StepCache c;
        return c;
    }

  private:
    StepCache() : root_(fs::path(CROWNPREP_TEST_CACHE_DIR) / "cli_pipeline") {
        fs::create_directories(root_);
    }

    struct Lock {
        int fd;
        explicit Lock(const fs::path& p) : fd(::open(p.c_str(), O_RDWR | O_CREAT, 0644)) {
            if (fd >= 0) ::flock(fd, LOCK_EX);
        }
        ~Lock() {
            if (fd >= 0) ::close(fd);  // releases the lock
        }
    };

    // The cache belongs to one build of the binary: a different size or time wipes it.
    void refresh_stamp() {
        std::error_code ec;
        const auto size = fs::file_size(CROWNPREP_BINARY, ec);
        const auto time = fs::last_write_time(CROWNPREP_BINARY, ec).time_since_epoch().count();
        const std::string stamp = std::to_string(size) + " " + std::to_string(time) + "\n";
        if (read_text(root_ / "stamp") == stamp) return;
        for (const auto& e : fs::directory_iterator(root_))
            if (e.path().filename() != ".lock") fs::remove_all(e.path());
        std::ofstream(root_ / "stamp") << stamp;
    }

    fs::path root_;
};

/// Runs `crownprep ARGS`; "" when it exits 0, else the exit code and output. Keeps the output in
/// `dir`/NAME.log for the tests to read.
std::string run_step(const fs::path& dir, const std::string& name, const std::string& args) {
    auto r = run_crownprep(args);
    std::ofstream(dir / (name + ".log")) << r.out;
    if (r.exit_code == 0) return {};
    return "crownprep " + args + "\nexit " + std::to_string(r.exit_code) + ":\n" + r.out;
}

// Perturbations of the CT landmarks (|e| <= 0.47 mm), as a clinician's picks would be off.
const Vector3d kPickError[4] = {
    {0.3, -0.2, 0.1}, {-0.25, 0.3, -0.2}, {0.1, 0.2, 0.35}, {-0.3, -0.3, 0.2}};

class CliPipeline : public ::testing::Test {
  protected:
    struct Truth {
        Isometry3d ct_to_scan = Isometry3d::Identity();
        std::vector<Vector3d> margin, landmarks_scan, landmarks_ct;
        Vector3d axis_origin, axis_direction;
    };

    // The sample case (seed 1), generated by `crownprep sample`.
    static const fs::path& sample() {
        static const fs::path dir = [] {
            std::string error;
            auto d = StepCache::instance().step(
                "sample", "sample --out OUT/case",
                [](const fs::path& out) {
                    return run_step(out, "sample",
                                    "sample --out " + sh_quote((out / "case").string()));
                },
                error);
            EXPECT_FALSE(d.empty()) << error;
            return d.empty() ? d : d / "case";
        }();
        return dir;
    }

    static const Truth& truth() {
        static const Truth truth_ = [] {
            Truth t;
            std::ifstream in(sample() / "truth.json");
            const auto j = nlohmann::json::parse(in);
            t.ct_to_scan = isometry(j["ct_to_scan"]);
            for (const auto& p : j["margin"]) t.margin.push_back(vec(p));
            for (const auto& p : j["landmarks"]["scan"]) t.landmarks_scan.push_back(vec(p));
            for (const auto& p : j["landmarks"]["ct"]) t.landmarks_ct.push_back(vec(p));
            t.axis_origin = vec(j["axis"]["origin"]);
            t.axis_direction = vec(j["axis"]["direction"]).normalized();
            return t;
        }();
        return truth_;
    }

    static const crownprep::app::Case& sample_case() {
        static const crownprep::app::Case c = [] {
            auto r = crownprep::app::load_case(sample() / "case.json");
            EXPECT_TRUE(r) << r.error().message;
            return r ? *r : crownprep::app::Case{};
        }();
        return c;
    }

    // A cached step: its folder, or empty (and a test failure) when it could not be made.
    static fs::path cached(const std::string& name, const std::string& args_with_OUT) {
        if (sample().empty()) return {};
        std::string error;
        auto d = StepCache::instance().step(
            name, args_with_OUT,
            [&](const fs::path& out) {
                std::string args = args_with_OUT;
                for (std::size_t at; (at = args.find("OUT/")) != std::string::npos;)
                    args.replace(at, 4, out.string() + "/");
                return run_step(out, name, args);
            },
            error);
        EXPECT_FALSE(d.empty()) << error;
        return d;
    }

    /// CT tooth: `crownprep reconstruct` at the case's segmentation seed (CT frame).
    static fs::path ct_mesh() {
        const auto& pick = sample_case().picks.segmentation_seed;
        const Vector3d seed = pick ? pick->mm : Vector3d::Zero();
        char s[128];
        std::snprintf(s, sizeof s, "%.17g,%.17g,%.17g", seed.x(), seed.y(), seed.z());
        const auto d =
            cached("ct", "reconstruct --dicom " + sh_quote((sample() / "cbct").string()) +
                             " --seed " + s + " --out OUT/ct.stl");
        return d.empty() ? d : d / "ct.stl";
    }

    /// Margin from the case's 8 margin picks on the scan, with the scan crown and the rest.
    static fs::path margin_dir() {
        return cached("margin",
                      "margin --mesh " + sh_quote((sample() / "scan.stl").string()) + " --points " +
                          sh_quote(points_arg(mm_of(sample_case().picks.margin))) +
                          " --out OUT/margin.json --crown OUT/crown.stl --rest OUT/rest.stl");
    }

    static std::vector<Vector3d> perturbed_ct_landmarks() {
        std::vector<Vector3d> p = truth().landmarks_ct;
        for (std::size_t i = 0; i < p.size() && i < 4; ++i) p[i] += kPickError[i];
        return p;
    }

    /// CT tooth onto the scan crown from the perturbed truth landmarks.
    static fs::path register_dir() {
        const fs::path ct = ct_mesh(), m = margin_dir();
        if (ct.empty() || m.empty()) return {};
        return cached("register",
                      "register --moving " + sh_quote(ct.string()) + " --fixed " +
                          sh_quote((m / "crown.stl").string()) + " --moving-points " +
                          sh_quote(points_arg(perturbed_ct_landmarks())) + " --fixed-points " +
                          sh_quote(points_arg(truth().landmarks_scan)) + " --out OUT/T.json");
    }

    static fs::path fuse_dir() {
        const fs::path ct = ct_mesh(), m = margin_dir(), r = register_dir();
        if (ct.empty() || m.empty() || r.empty()) return {};
        return cached("fuse", "fuse --ct " + sh_quote(ct.string()) + " --scan " +
                                  sh_quote((m / "crown.stl").string()) + " --transform " +
                                  sh_quote((r / "T.json").string()) + " --out OUT/fused.stl");
    }

    static fs::path axis_dir() {
        const fs::path f = fuse_dir();
        if (f.empty()) return {};
        const auto& pick = sample_case().picks.axis_origin;
        const Vector3d o = pick ? pick->mm : Vector3d::Zero();
        char s[128];
        std::snprintf(s, sizeof s, "%.17g,%.17g,%.17g", o.x(), o.y(), o.z());
        return cached("axis", "axis --mesh " + sh_quote((f / "fused.stl").string()) + " --origin " +
                                  s + " --out OUT/axis.json");
    }

    /// Runs `crownprep ARGS` expecting a refusal: a non-zero exit, `expected` in the message,
    /// and nothing at `out`.
    static void expect_refused(const std::string& args, const fs::path& out,
                               const std::string& expected, int expected_exit) {
        fs::remove(out);
        auto r = run_crownprep(args);
        EXPECT_EQ(r.exit_code, expected_exit) << args << "\n" << r.out;
        EXPECT_NE(r.out.find(expected), std::string::npos)
            << "the message should say '" << expected << "': " << r.out;
        EXPECT_FALSE(fs::exists(out)) << "no output on refusal: " << out;
    }

    static fs::path scratch() {
        static const fs::path d = [] {
            auto p = fs::temp_directory_path() /
                     ("crownprep_cli_pipeline_" + std::to_string(::getpid()));
            fs::create_directories(p);
            return p;
        }();
        return d;
    }
    static void TearDownTestSuite() {
        std::error_code ec;
        fs::remove_all(scratch(), ec);
    }
};

// ---- reconstruct ---------------------------------------------------------------------------

TEST_F(CliPipeline, ReconstructWithoutASeedIsTheTooth) {
    const fs::path dir =
        cached("ct_auto", "reconstruct --dicom " + sh_quote((sample() / "cbct").string()) +
                              " --out OUT/ct.stl");
    ASSERT_FALSE(dir.empty());
    const std::string log = read_text(dir / "ct_auto.log");
    EXPECT_NE(log.find("seeded in the largest enamel component"), std::string::npos) << log;
    EXPECT_NE(log.find("\"seed_from\": \"enamel\""), std::string::npos) << log;
    auto recon = geo::read_mesh(dir / "ct.stl");
    auto tooth = geo::read_mesh(sample() / "tooth_truth.stl");
    ASSERT_TRUE(recon && tooth);
    // The truth is in the scan frame, the CBCT in its own: compare in the CT frame.
    const geo::TriMesh truth_ct = transformed(*tooth, truth().ct_to_scan.inverse());
    const geo::MeshInfo info = geo::analyze_mesh(*recon);
    ASSERT_TRUE(info.closed && info.volume_mm3);
    const double true_volume = *geo::analyze_mesh(truth_ct).volume_mm3;
    const geo::TriangleBvh to_truth(truth_ct), to_recon(*recon);
    double sum = 0;
    for (auto v : recon->vertices())
        sum += to_truth.closest_point(geo::to_eigen(recon->point(v)))->distance;
    for (auto v : truth_ct.vertices())
        sum += to_recon.closest_point(geo::to_eigen(truth_ct.point(v)))->distance;
    const double mean = sum / double(recon->n_vertices() + truth_ct.n_vertices());
    std::printf(
        "[ reconstruct ] no seed: %.1f mm3 (true tooth %.1f), mean surface distance %.4f mm\n",
        *info.volume_mm3, true_volume, mean);
    // Measured: 799 mm3 (-4.7 %, the 1200 HU iso-surface sits inside the partial-volume
    // midpoint), 0.068 mm; the bone would be far off both.
    EXPECT_NEAR(*info.volume_mm3, true_volume, 0.1 * true_volume);
    EXPECT_LT(mean, 0.1);
}

// ---- register ------------------------------------------------------------------------------

TEST_F(CliPipeline, RegisterRecoversTheCtToScanMotionFromPerturbedLandmarks) {
    const fs::path dir = register_dir();
    ASSERT_FALSE(dir.empty());
    std::ifstream in(dir / "T.json");
    const auto j = nlohmann::json::parse(in, nullptr, false);
    ASSERT_FALSE(j.is_discarded()) << read_text(dir / "T.json");
    ASSERT_TRUE(j.contains("matrix") && j["matrix"].size() == 4u);
    for (const char* key : {"rms_mm", "iterations", "overlap"})
        ASSERT_TRUE(j.contains(key) && j[key].is_number()) << key;
    const Isometry3d T = isometry(j["matrix"]);
    EXPECT_NEAR(T.linear().determinant(), 1.0, 1e-9);
    EXPECT_TRUE(T.matrix().row(3).isApprox(Eigen::RowVector4d(0, 0, 0, 1)));

    // Error of the motion: its rotation angle, and the displacement it leaves at the tooth's centre
    // (the truth axis origin, CEJ centre) and, worst, at any of the four landmarks.
    const Isometry3d& truth_T = truth().ct_to_scan;
    const double rot_deg = rotation_error_deg(T, truth_T);
    const Vector3d centre_ct = truth_T.inverse() * truth().axis_origin;
    const double trans_mm = (T * centre_ct - truth_T * centre_ct).norm();
    double landmark_mm = 0;
    for (const auto& p : truth().landmarks_ct)
        landmark_mm = std::max(landmark_mm, (T * p - truth_T * p).norm());
    std::printf(
        "[ register ] rms %.4f mm, %d iterations, overlap %.3f; rotation error %.4f deg, "
        "translation error %.4f mm at the CEJ centre, %.4f mm at worst landmark\n",
        j["rms_mm"].get<double>(), j["iterations"].get<int>(), j["overlap"].get<double>(), rot_deg,
        trans_mm, landmark_mm);
    // The landmark fit alone, for comparison: ICP must do much better.
    auto lm_only = geo::align_landmarks(perturbed_ct_landmarks(), truth().landmarks_scan);
    ASSERT_TRUE(lm_only) << lm_only.error().message;
    double lm_only_mm = 0;
    for (const auto& p : truth().landmarks_ct)
        lm_only_mm = std::max(lm_only_mm, (*lm_only * p - truth_T * p).norm());
    std::printf(
        "[ register ] landmarks alone: rotation error %.4f deg, %.4f mm at worst landmark\n",
        rotation_error_deg(*lm_only, truth_T), lm_only_mm);
    // The registrar crops the scan around the placed CT tooth (3 -> 0.15 mm) and runs ICP each
    // round with the CT's normal offset estimated (the 1200 HU iso-surface lies inside the true
    // tooth, so the offset is positive). Bounds: the targets, 0.05 deg and 0.02 mm.
    EXPECT_LT(rot_deg, 0.05);
    EXPECT_LT(trans_mm, 0.02);
    EXPECT_LT(landmark_mm, 0.02);
    EXPECT_LT(landmark_mm, 0.25 * lm_only_mm);
    EXPECT_LT(j["rms_mm"].get<double>(), 0.065);
    // "converged" says whether the last crop round stopped by its tolerance; the accuracy above is
    // what counts (seen false once with the same accuracy).
    EXPECT_TRUE(j["converged"].is_boolean());
    EXPECT_GE(j["score"].get<double>(), 0.5);
    EXPECT_GT(j["normal_offset_mm"].get<double>(), 0.01);
    EXPECT_LT(j["normal_offset_mm"].get<double>(), 0.08);
    EXPECT_GT(j["iterations"].get<int>(), 0);
    EXPECT_GT(j["overlap"].get<double>(), 0.2);
    EXPECT_LE(j["overlap"].get<double>(), 1.0);
    EXPECT_EQ(j["landmark_residuals_mm"].size(), 4u);
}

TEST_F(CliPipeline, RegisterRefusesBadInputWithoutWritingT) {
    const fs::path ct = ct_mesh(), m = margin_dir();
    ASSERT_FALSE(ct.empty() || m.empty());
    const fs::path out = scratch() / "T.json";
    const std::string crown = sh_quote((m / "crown.stl").string());
    const std::string good_ct_points = sh_quote(points_arg(perturbed_ct_landmarks()));
    const std::string good_scan_points = sh_quote(points_arg(truth().landmarks_scan));
    auto args = [&](const std::string& moving, const std::string& mp, const std::string& fp) {
        return "register --moving " + moving + " --fixed " + crown + " --moving-points " + mp +
               " --fixed-points " + fp + " --out " + sh_quote(out.string());
    };
    // missing file
    expect_refused(
        args(sh_quote((scratch() / "no_such_ct.stl").string()), good_ct_points, good_scan_points),
        out, "no_such_ct.stl", 2);
    // wrong point count: 4 CT picks, 3 scan picks
    std::vector<Vector3d> three = truth().landmarks_scan;
    three.pop_back();
    expect_refused(args(sh_quote(ct.string()), good_ct_points, sh_quote(points_arg(three))), out,
                   "3", 2);
    // non-finite point
    expect_refused(args(sh_quote(ct.string()), "'nan,1,2;0,0,1;1,0,0;0,1,0'", good_scan_points),
                   out, "--moving-points point 1", 1);
    // picks far from the surface: every CT pick 8 mm off along x
    std::vector<Vector3d> far = truth().landmarks_ct;
    for (auto& p : far) p.x() += 8.0;
    expect_refused(args(sh_quote(ct.string()), sh_quote(points_arg(far)), good_scan_points), out,
                   "from the surface", 2);
}

// ---- fuse ----------------------------------------------------------------------------------

TEST_F(CliPipeline, FuseGivesAClosedToothWithTheScanCrownAndTheCtRoots) {
    const fs::path dir = fuse_dir(), r = register_dir(), m = margin_dir();
    ASSERT_FALSE(dir.empty() || r.empty() || m.empty());
    auto fused = geo::read_mesh(dir / "fused.stl");
    ASSERT_TRUE(fused) << fused.error().message;
    const geo::MeshInfo info = geo::analyze_mesh(*fused);
    EXPECT_TRUE(info.closed);
    EXPECT_EQ(info.components, 1u);

    auto tooth = geo::read_mesh(sample() / "tooth_truth.stl");
    auto crown = geo::read_mesh(m / "crown.stl");
    auto ct = geo::read_mesh(ct_mesh());
    ASSERT_TRUE(tooth && crown && ct);
    std::ifstream in(r / "T.json");
    const Isometry3d T = isometry(nlohmann::json::parse(in)["matrix"]);
    const geo::TriMesh ct_in_scan = transformed(*ct, T);
    const geo::TriangleBvh truth_bvh(*tooth), crown_bvh(*crown), ct_bvh(ct_in_scan);

    // Crown: fused vertices on the scan crown, against the true tooth, before and after fusion.
    double after = 0, worst = 0, before = 0, root_moved = 0;
    std::size_t n = 0, n_before = 0;
    for (auto v : fused->vertices()) {
        const Vector3d p = geo::to_eigen(fused->point(v));
        const double to_crown = crown_bvh.closest_point(p)->distance;
        if (to_crown < 0.05) {
            const double d = truth_bvh.closest_point(p)->distance;
            after += d;
            worst = std::max(worst, d);
            ++n;
        } else if (to_crown > 3.0) {  // roots: where fusion must not move anything
            root_moved = std::max(root_moved, ct_bvh.closest_point(p)->distance);
        }
    }
    for (auto v : ct_in_scan.vertices()) {
        const Vector3d p = geo::to_eigen(ct_in_scan.point(v));
        if (crown_bvh.closest_point(p)->distance < 0.3) {
            before += truth_bvh.closest_point(p)->distance;
            ++n_before;
        }
    }
    ASSERT_GT(n, 1000u);
    ASSERT_GT(n_before, 1000u);
    std::printf(
        "[ fuse ] %zu faces; crown (%zu vertices) vs true tooth: mean %.4f max %.4f mm "
        "(registered CT before fusion: mean %.4f mm); roots moved <= %.2e mm\n",
        info.faces, n, after / double(n), worst, before / double(n_before), root_moved);
    EXPECT_LT(after / double(n), 0.02);
    EXPECT_LT(worst, 0.1);
    EXPECT_LT(after / double(n), before / double(n_before));
    EXPECT_LT(root_moved, 1e-4);  // float32 STL round trip
}

TEST_F(CliPipeline, FuseRefusesBadInputWithoutWritingTheMesh) {
    const fs::path ct = ct_mesh(), m = margin_dir();
    ASSERT_FALSE(ct.empty() || m.empty());
    const fs::path out = scratch() / "fused.stl", t = scratch() / "T_bad.json";
    auto args = [&](const fs::path& ct_path) {
        return "fuse --ct " + sh_quote(ct_path.string()) + " --scan " +
               sh_quote((m / "crown.stl").string()) + " --transform " + sh_quote(t.string()) +
               " --out " + sh_quote(out.string());
    };
    auto write_t = [&](const std::string& matrix) {
        std::ofstream(t) << "{\"matrix\": " << matrix << "}";
    };
    const std::string identity = "[[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]";
    write_t(identity);
    expect_refused(args(scratch() / "no_such_ct.stl"), out, "no_such_ct.stl", 2);
    fs::remove(t);
    expect_refused(args(ct), out, "T_bad.json", 2);  // missing transform file
    write_t("[[1,0,0,0],[0,1,0,0],[0,0,1,0]]");      // wrong row count
    expect_refused(args(ct), out, "4 rows", 2);
    write_t("[[1,0,0,0],[0,1,0,0],[0,0,\"nan\",0],[0,0,0,1]]");  // non-finite entry
    expect_refused(args(ct), out, "(3, 3) is not a finite number", 2);
    write_t("[[2,0,0,0],[0,2,0,0],[0,0,2,0],[0,0,0,1]]");  // not rigid
    expect_refused(args(ct), out, "not a rigid motion", 2);
    // The identity leaves the CT tooth in its own frame, far from the scan crown.
    write_t(identity);
    expect_refused(args(ct), out, "check the registration transform", 2);  // NotFound: bad input (one mapping for every command)
}

// ---- margin --------------------------------------------------------------------------------

TEST_F(CliPipeline, MarginFromEightPicksIsAClosedLoopOnTheTrueMargin) {
    const fs::path dir = margin_dir();
    ASSERT_FALSE(dir.empty());
    ASSERT_EQ(sample_case().picks.margin.size(), 8u);
    std::ifstream in(dir / "margin.json");
    const auto j = nlohmann::json::parse(in);
    std::vector<Vector3d> loop;
    for (const auto& p : j["points"]) loop.push_back(vec(p));
    ASSERT_GT(loop.size(), 100u);

    // Closed and evenly sampled: the closing step is like the others.
    std::vector<double> steps;
    for (std::size_t i = 0; i < loop.size(); ++i)
        steps.push_back((loop[(i + 1) % loop.size()] - loop[i]).norm());
    const double closing = steps.back();
    std::nth_element(steps.begin(), steps.begin() + steps.size() / 2, steps.end());
    const double median = steps[steps.size() / 2];
    EXPECT_LT(closing, 2.0 * median);
    EXPECT_NEAR(median, 0.15, 0.05);

    // On the true margin, and around all of it (both directions).
    double mean = 0, worst = 0, back = 0;
    for (const auto& p : loop) {
        const double d = crownprep::fixtures::distance_to_closed_polyline(p, truth().margin);
        mean += d;
        worst = std::max(worst, d);
    }
    mean /= double(loop.size());
    for (const auto& p : truth().margin)
        back = std::max(back, crownprep::fixtures::distance_to_closed_polyline(p, loop));
    const double len = loop_length(loop), true_len = loop_length(truth().margin);
    std::printf(
        "[ margin ] %zu points, length %.2f mm (truth %.2f); to the true margin: mean %.4f "
        "max %.4f mm; true margin to it: max %.4f mm\n",
        loop.size(), len, true_len, mean, worst, back);
    EXPECT_LT(mean, 0.05);
    EXPECT_LT(worst, 0.2);
    EXPECT_LT(back, 0.2);
    EXPECT_NEAR(len, true_len, 0.03 * true_len);

    // --crown and --rest: both there, the crown a disc whose boundary is the rest's inner one.
    auto crown = geo::read_mesh(dir / "crown.stl");
    auto rest = geo::read_mesh(dir / "rest.stl");
    ASSERT_TRUE(crown) << crown.error().message;
    ASSERT_TRUE(rest) << rest.error().message;
    const geo::MeshInfo ci = geo::analyze_mesh(*crown), ri = geo::analyze_mesh(*rest);
    EXPECT_EQ(ci.boundary_loops, 1u);
    EXPECT_EQ(ci.components, 1u);
    EXPECT_GE(ri.boundary_loops, 2u);  // the scan's own border and the cut
    const std::vector<Vector3d> cb = boundary_points(*crown), rb = boundary_points(*rest);
    ASSERT_GT(cb.size(), 50u);
    double unmatched = 0, off_margin = 0;
    for (const auto& p : cb) {
        double best = std::numeric_limits<double>::infinity();
        for (const auto& q : rb) best = std::min(best, (p - q).squaredNorm());
        unmatched = std::max(unmatched, std::sqrt(best));
        off_margin =
            std::max(off_margin, crownprep::fixtures::distance_to_closed_polyline(p, loop));
    }
    EXPECT_LT(unmatched, 1e-6) << "every crown boundary vertex is a rest boundary vertex";
    EXPECT_LT(off_margin, 0.05) << "the cut follows the margin";
    EXPECT_GT(ci.area_mm2, 50.0);
}

TEST_F(CliPipeline, MarginRefusesBadInputWithoutWritingAnything) {
    ASSERT_FALSE(sample().empty());
    const fs::path out = scratch() / "margin.json", crown = scratch() / "crown.stl";
    const std::string scan = sh_quote((sample() / "scan.stl").string());
    auto args = [&](const std::string& mesh, const std::string& points) {
        return "margin --mesh " + mesh + " --points " + points + " --out " +
               sh_quote(out.string()) + " --crown " + sh_quote(crown.string());
    };
    const std::vector<Vector3d> picks = mm_of(sample_case().picks.margin);
    expect_refused(
        args(sh_quote((scratch() / "no_such_scan.stl").string()), sh_quote(points_arg(picks))), out,
        "no_such_scan.stl", 2);
    expect_refused(args(scan, sh_quote(points_arg({picks[0], picks[4]}))), out, "at least 3", 1);
    expect_refused(args(scan, "'1,2,3;4,5,inf;7,8,9'"), out, "--points point 2", 1);
    std::vector<Vector3d> far = picks;
    for (auto& p : far) p.z() += 10.0;
    expect_refused(args(scan, sh_quote(points_arg(far))), out, "from the mesh", 2);
    EXPECT_FALSE(fs::exists(crown));
}

// ---- axis ----------------------------------------------------------------------------------

TEST_F(CliPipeline, AxisOfTheFusedToothIsWithinOneAndAHalfDegreesOfTheTruth) {
    const fs::path dir = axis_dir();
    ASSERT_FALSE(dir.empty());
    std::ifstream in(dir / "axis.json");
    const auto j = nlohmann::json::parse(in);
    const Vector3d d = vec(j["direction"]), o = vec(j["origin"]);
    EXPECT_NEAR(d.norm(), 1.0, 1e-9);
    const double angle =
        std::acos(std::clamp(d.dot(truth().axis_direction), -1.0, 1.0)) * 180.0 / std::numbers::pi;
    const Vector3d w = truth().axis_origin - o;
    const double offset = (w - w.dot(d) * d).norm();
    std::printf("[ axis ] angle to the true axis %.3f deg, true origin %.3f mm off the line\n",
                angle, offset);
    EXPECT_LT(angle, 1.5);
    EXPECT_LT(offset, 0.5);
}

TEST_F(CliPipeline, AxisRefusesBadInputWithoutWritingAnything) {
    ASSERT_FALSE(sample().empty());
    const fs::path ct =
        ct_mesh();  // small (26k faces): the far-origin case builds its heat operator
    ASSERT_FALSE(ct.empty());
    const fs::path out = scratch() / "axis.json";
    const std::string tooth = sh_quote(ct.string());
    auto args = [&](const std::string& mesh, const std::string& origin) {
        return "axis --mesh " + mesh + " --origin " + origin + " --out " + sh_quote(out.string());
    };
    const Vector3d o = truth().landmarks_ct.at(3);  // the central fossa, CT frame
    const std::string good = points_arg({o});
    expect_refused(args(sh_quote((scratch() / "no_such_tooth.stl").string()), good), out,
                   "no_such_tooth.stl", 2);
    expect_refused(args(tooth, "1,2"), out, "--origin", 1);
    expect_refused(args(tooth, "nan,0,0"), out, "--origin", 1);
    expect_refused(args(tooth, points_arg({o + Vector3d(40.0, 0, 0)})), out, "from the surface", 2);
}

}  // namespace

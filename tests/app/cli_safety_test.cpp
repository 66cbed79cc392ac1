// No command overwrites its input, and a command that fails leaves nothing behind: every writing
// subcommand is run the way a user mistypes it (an output named like one of its inputs, inside
// an input folder, or a folder that holds an input) and must refuse with exit code 2 and a
// message that names both flags, the input's bytes unchanged; commands that fail on bad input
// must leave no output file, no temporary and no staging folder.

#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "app/cli/output_batch.h"
#include "app/run_crownprep.h"
#include "fixtures/fixtures.h"
#include "geometry/io/atomic_file.h"

namespace fs = std::filesystem;
using crownprep::fixtures::read_bytes;
using crownprep::fixtures::listing;
namespace geo = crownprep::geo;
using crownprep::clitest::run_crownprep;
using crownprep::clitest::sh_quote;
using crownprep::fixtures::temp_dir;

namespace {

void write_bytes(const fs::path& p, const std::string& text) {
    std::ofstream(p, std::ios::binary) << text;
}

/// A closed tetrahedron (mm) as ASCII STL: a real mesh, so a command that wrongly read before
/// checking its outputs would get further than a parse error.
std::string tetrahedron_stl() {
    return "solid tet\n"
           "facet normal 0 0 -1\nouter loop\nvertex 0 0 0\nvertex 0 5 0\nvertex 5 0 "
           "0\nendloop\nendfacet\n"
           "facet normal 0 -1 0\nouter loop\nvertex 0 0 0\nvertex 5 0 0\nvertex 0 0 "
           "5\nendloop\nendfacet\n"
           "facet normal -1 0 0\nouter loop\nvertex 0 0 0\nvertex 0 0 5\nvertex 0 5 "
           "0\nendloop\nendfacet\n"
           "facet normal 1 1 1\nouter loop\nvertex 5 0 0\nvertex 0 5 0\nvertex 0 0 "
           "5\nendloop\nendfacet\n"
           "endsolid tet\n";
}


/// A folder of inputs for every command: meshes, JSON files, a volume folder and file, a case.
class CliSafety : public ::testing::Test {
  protected:
    void SetUp() override {
        dir_ = temp_dir("cli_safety");
        for (const char* mesh : {"scan.stl", "ct.stl", "tooth.stl", "prep.stl", "pulp.stl"})
            write_bytes(dir_ / mesh, tetrahedron_stl());
        write_bytes(dir_ / "axis.json", R"({"origin": [1, 1, 1], "direction": [0, 0, 1]})");
        write_bytes(dir_ / "margin.json", R"({"points": [[0, 0, 1], [1, 0, 1], [0, 1, 1]]})");
        write_bytes(dir_ / "transform.json",
                    R"({"matrix": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]})");
        write_bytes(
            dir_ / "design.json",
            R"({"occlusal_reduction_mm": 2, "shoulder_width_mm": 1, "convergence_deg": 6})");
        write_bytes(dir_ / "path.json", R"({"layers": []})");
        write_bytes(dir_ / "volume.nrrd", "NRRD0004\n");
        fs::create_directories(dir_ / "cbct");
        write_bytes(dir_ / "cbct" / "slice_0001.dcm", "not really DICOM");
        fs::create_directories(dir_ / "real");
        write_bytes(dir_ / "real" / "Ref_Mesh_Tag=0_FDI=36.stl", tetrahedron_stl());
        write_bytes(
            dir_ / "case.json",
            R"({"format": "crownprep-case", "version": 1, "inputs": {"scan": "scan.stl"}})");
        for (const auto& e : fs::recursive_directory_iterator(dir_))
            if (e.is_regular_file()) before_[e.path()] = read_bytes(e.path());
    }

    fs::path in(const std::string& name) const { return dir_ / name; }
    std::string q(const std::string& name) const { return sh_quote(in(name).string()); }

    /// Runs `arguments`; expects the refusal: exit 2, a message naming `out_flag` and `words`,
    /// and every input file byte for byte as before, no new file anywhere in the folder.
    void expect_refused(const std::string& arguments, const std::string& out_flag,
                        const std::string& words) {
        SCOPED_TRACE(arguments);
        const auto r = run_crownprep(arguments);
        EXPECT_EQ(r.exit_code, 2) << r.out;
        EXPECT_NE(r.out.find(out_flag + " '"), std::string::npos) << r.out;
        EXPECT_NE(r.out.find(words), std::string::npos) << r.out;
        std::size_t files = 0;
        for (const auto& e : fs::recursive_directory_iterator(dir_)) {
            if (!e.is_regular_file()) continue;
            ++files;
            auto it = before_.find(e.path());
            ASSERT_NE(it, before_.end()) << "new file " << e.path();
            EXPECT_EQ(read_bytes(e.path()), it->second) << e.path() << " changed";
        }
        EXPECT_EQ(files, before_.size());
    }

    fs::path dir_;
    std::map<fs::path, std::string> before_;
};

constexpr const char* kIsTheInput = "is the input";

}  // namespace

TEST_F(CliSafety, AxisRefusesTheIssuesExample) {
    // The issue's words: `crownprep axis --mesh scan.stl --origin 0,0,5 --out scan.stl`.
    expect_refused("axis --mesh " + q("scan.stl") + " --origin 0,0,5 --out " + q("scan.stl"),
                   "--out", "is the input --mesh");
    // Spelled differently: ./, a redundant folder step, a symbolic link to the input.
    expect_refused(
        "axis --mesh " + q("scan.stl") + " --out " + sh_quote((dir_ / "." / "scan.stl").string()),
        "--out", kIsTheInput);
    expect_refused("axis --mesh " + q("scan.stl") + " --out " +
                       sh_quote((dir_ / "cbct" / ".." / "scan.stl").string()),
                   "--out", kIsTheInput);
    fs::create_symlink(in("scan.stl"), dir_ / "link.stl");
    const auto r = run_crownprep("axis --mesh " + q("link.stl") + " --out " + q("scan.stl"));
    EXPECT_EQ(r.exit_code, 2) << r.out;
    EXPECT_EQ(read_bytes(in("scan.stl")), tetrahedron_stl());
    fs::remove(dir_ / "link.stl");
}

TEST_F(CliSafety, EveryMeshCommandRefusesAnOutputThatIsAnInput) {
    const std::string pts = " --points '0,0,1;1,0,1;0,1,1'";
    for (const char* flag : {"--out", "--crown", "--rest"})
        expect_refused("margin --mesh " + q("scan.stl") + pts + " --out " + q("m.json") + " " +
                           flag + " " + q("scan.stl"),
                       flag, "is the input --mesh");

    for (const char* input : {"ct.stl", "scan.stl"}) {
        expect_refused("register --moving " + q("ct.stl") + " --fixed " + q("scan.stl") +
                           " --auto --out " + q(input),
                       "--out", kIsTheInput);
        expect_refused("register --moving " + q("ct.stl") + " --fixed " + q("scan.stl") +
                           " --auto --out " + q("t.json") + " --aligned " + q(input),
                       "--aligned", kIsTheInput);
    }

    const std::string fuse = "fuse --ct " + q("ct.stl") + " --scan " + q("scan.stl") +
                             " --transform " + q("transform.json") + " --pulp " + q("pulp.stl");
    for (const char* input : {"ct.stl", "scan.stl", "transform.json", "pulp.stl"}) {
        expect_refused(fuse + " --out " + q(input) + " --pulp-out " + q("p.stl"), "--out",
                       kIsTheInput);
        expect_refused(fuse + " --out " + q("f.stl") + " --pulp-out " + q(input), "--pulp-out",
                       kIsTheInput);
    }

    expect_refused("axis --mesh " + q("tooth.stl") + " --out " + q("tooth.stl"), "--out",
                   "is the input --mesh");

    const std::string design = "design --tooth " + q("tooth.stl") + " --margin " +
                               q("margin.json") + " --axis " + q("axis.json") + " --pulp " +
                               q("pulp.stl");
    for (const char* input : {"tooth.stl", "margin.json", "axis.json", "pulp.stl"}) {
        expect_refused(design + " --out " + q(input), "--out", kIsTheInput);
        expect_refused(design + " --out " + q("p.stl") + " --design-json " + q(input),
                       "--design-json", kIsTheInput);
    }
    // The default DESIGN.json beside PREP.stl (x.stl -> x.design.json) is an output too: an
    // input of that name is not overwritten.
    write_bytes(in("x.design.json"), "{}");
    before_[in("x.design.json")] = "{}";
    expect_refused("design --tooth " + q("tooth.stl") + " --margin " + q("margin.json") +
                       " --axis " + q("axis.json") + " --pulp " + q("x.design.json") + " --out " +
                       q("x.stl"),
                   "--design-json", kIsTheInput);

    const std::string evaluate = "evaluate --before " + q("tooth.stl") + " --after " +
                                 q("prep.stl") + " --axis " + q("axis.json") + " --design " +
                                 q("design.json") + " --pulp " + q("pulp.stl");
    for (const char* input : {"tooth.stl", "prep.stl", "axis.json", "design.json", "pulp.stl"})
        expect_refused(evaluate + " --out " + q(input), "--out", kIsTheInput);

    const std::string laser = "laser --before " + q("tooth.stl") + " --after " + q("prep.stl") +
                              " --axis " + q("axis.json");
    for (const char* input : {"tooth.stl", "prep.stl", "axis.json"})
        expect_refused(laser + " --out " + q(input), "--out", kIsTheInput);

    const std::string ablate = "ablate --tooth " + q("tooth.stl") + " --path " + q("path.json") +
                               " --design " + q("prep.stl");
    for (const char* input : {"tooth.stl", "path.json", "prep.stl"}) {
        expect_refused(ablate + " --out " + q(input), "--out", kIsTheInput);
        expect_refused(ablate + " --out " + q("r.stl") + " --report " + q(input), "--report",
                       kIsTheInput);
    }
}

TEST_F(CliSafety, VolumeCommandsRefuseTheVolumeAndItsFolder) {
    expect_refused("reconstruct --dicom " + q("volume.nrrd") + " --out " + q("volume.nrrd"),
                   "--out", "is the input --dicom");
    expect_refused("reconstruct --dicom " + q("cbct") + " --out " + q("cbct/tooth.stl"), "--out",
                   "inside the input --dicom folder");
    expect_refused("reconstruct --dicom " + q("cbct") + " --out " + q("t.stl") + " --pulp " +
                       q("cbct/slice_0001.dcm"),
                   "--pulp", "inside the input --dicom folder");
}

TEST_F(CliSafety, FolderCommandsRefuseAFolderThatHoldsAnInput) {
    // run replaces its --out folder as a whole: never the case's own folder or an input folder.
    expect_refused("run " + q("case.json") + " --out " + sh_quote(dir_.string()), "--out",
                   "holds the input CASE.json");
    expect_refused("run " + q("case.json") + " --out " + q("case.json"), "--out", kIsTheInput);
    // study: the output folder may be neither the --real folder, inside it, nor above it.
    const std::string study = "study --cases 0 --real " + q("real") + " --out ";
    expect_refused(study + q("real"), "--out", kIsTheInput);
    expect_refused(study + q("real/report"), "--out", "inside the input --real folder");
    expect_refused(study + sh_quote(dir_.string()), "--out", "holds the input --real");
}

TEST_F(CliSafety, OutputsOfOneCommandMustDiffer) {
    expect_refused("margin --mesh " + q("scan.stl") + " --points '0,0,1;1,0,1;0,1,1' --out " +
                       q("m.stl") + " --crown " + q("m.stl"),
                   "--crown", "is also --out");
    expect_refused("margin --mesh " + q("scan.stl") + " --points '0,0,1;1,0,1;0,1,1' --out " +
                       q("m.json") + " --crown " + q("c.stl") + " --rest " + q("c.stl"),
                   "--rest", "is also --crown");
    expect_refused("design --tooth " + q("tooth.stl") + " --margin " + q("margin.json") +
                       " --axis " + q("axis.json") + " --out " + q("p.stl") + " --design-json " +
                       q("p.stl"),
                   "--design-json", "is also --out");
    expect_refused("ablate --tooth " + q("tooth.stl") + " --path " + q("path.json") + " --out " +
                       q("r.stl") + " --report " + q("r.stl"),
                   "--report", "is also --out");
}

TEST_F(CliSafety, AMissingOutputFolderIsSaidBeforeAnyWork) {
    expect_refused("axis --mesh " + q("tooth.stl") + " --out " + q("nowhere/axis.json"), "--out",
                   "does not exist");
    expect_refused("axis --mesh " + q("tooth.stl") + " --out " + q("cbct"), "--out", "is a folder");
}

TEST_F(CliSafety, SampleForceReplacesOnlyAnEarlierSample) {
    // The user's folder of files is not an earlier sample: --force must not wipe it.
    expect_refused("sample --force --out " + q("real"), "--out", "--force replaces only");
}

TEST_F(CliSafety, RenderRefusesItsInputWhereTheBuildHasAWindow) {
    const auto r = run_crownprep("render " + q("scan.stl") + " --out " + q("scan.stl"));
    if (r.out.find("no GUI") != std::string::npos) {
        EXPECT_EQ(r.exit_code, 1) << r.out;  // headless build: no render at all
    } else {
        EXPECT_EQ(r.exit_code, 2) << r.out;
        EXPECT_NE(r.out.find(kIsTheInput), std::string::npos) << r.out;
    }
    EXPECT_EQ(read_bytes(in("scan.stl")), tetrahedron_stl());
}

TEST(CliFailureLeavesNothing, BadInputWritesNoOutputFile) {
    const fs::path dir = temp_dir("cli_fail_nothing");
    write_bytes(dir / "empty.stl", "solid e\nendsolid e\n");
    write_bytes(dir / "tooth.stl", tetrahedron_stl());
    write_bytes(dir / "garbage.json", "{ this is not json");
    write_bytes(dir / "axis.json", R"({"origin": [1, 1, 1], "direction": [0, 0, 1]})");
    // A margin far from the tooth: read fine, the design then fails.
    write_bytes(dir / "far_margin.json",
                R"({"points": [[100, 0, 1], [101, 0, 1], [100, 1, 1], [99, 0, 1]]})");
    fs::create_directories(dir / "emptydir");
    const auto inputs = listing(dir);
    auto p = [&](const char* name) { return sh_quote((dir / name).string()); };
    const std::vector<std::string> failing = {
        "axis --mesh " + p("empty.stl") + " --out " + p("axis_out.json"),
        "margin --mesh " + p("empty.stl") + " --points '0,0,1;1,0,1;0,1,1' --out " + p("m.json") +
            " --crown " + p("c.stl") + " --rest " + p("r.stl"),
        "margin --mesh " + p("tooth.stl") + " --points '90,0,1;91,0,1;90,1,1' --out " +
            p("m.json") + " --crown " + p("c.stl") + " --rest " + p("r.stl"),
        "design --tooth " + p("tooth.stl") + " --margin " + p("garbage.json") + " --axis " +
            p("axis.json") + " --out " + p("prep.stl"),
        "design --tooth " + p("tooth.stl") + " --margin " + p("far_margin.json") + " --axis " +
            p("axis.json") + " --out " + p("prep.stl"),
        "reconstruct --dicom " + p("emptydir") + " --out " + p("t.stl") + " --pulp " + p("pp.stl"),
        "register --moving " + p("empty.stl") + " --fixed " + p("tooth.stl") + " --auto --out " +
            p("t.json") + " --aligned " + p("a.stl"),
        "fuse --ct " + p("tooth.stl") + " --scan " + p("tooth.stl") + " --transform " +
            p("garbage.json") + " --out " + p("f.stl"),
        "evaluate --before " + p("empty.stl") + " --after " + p("tooth.stl") + " --out " +
            p("e.json"),
        "laser --before " + p("tooth.stl") + " --after " + p("tooth.stl") + " --axis " +
            p("garbage.json") + " --out " + p("l.json"),
        "ablate --tooth " + p("tooth.stl") + " --path " + p("garbage.json") + " --out " +
            p("ab.stl") + " --report " + p("ab.json"),
    };
    for (const auto& args : failing) {
        SCOPED_TRACE(args);
        const auto r = run_crownprep(args);
        EXPECT_TRUE(r.exit_code == 2 || r.exit_code == 3) << r.exit_code << ": " << r.out;
        EXPECT_NE(r.out.find("crownprep "), std::string::npos) << r.out;
        EXPECT_EQ(listing(dir), inputs) << "a failed command left a file behind";
    }
}

// The batch itself, where a failing second write can be made on purpose.
TEST(OutputBatch, NothingAppearsUntilCommitAndAFailedBatchLeavesTheOldFiles) {
    const fs::path dir = temp_dir("output_batch");
    write_bytes(dir / "a.txt", "old a");
    {
        crownprep::cli::OutputBatch batch;
        ASSERT_TRUE(batch.write(dir / "a.txt", [](const fs::path& p) {
            return geo::write_text_atomically(p, "new a");
        }));
        auto second = batch.write(dir / "b.txt", [](const fs::path& p) -> geo::Result<void> {
            return geo::make_error(geo::ErrorCode::Io, "cannot write '" + p.string() + "'");
        });
        ASSERT_FALSE(second);
        // The message names the user's file, not the staging path.
        EXPECT_NE(second.error().message.find((dir / "b.txt").string()), std::string::npos)
            << second.error().message;
        EXPECT_EQ(second.error().message.find(".crownprep-partial"), std::string::npos)
            << second.error().message;
        // Not committed: the command returns here.
    }
    EXPECT_EQ(read_bytes(dir / "a.txt"), "old a");
    EXPECT_EQ(listing(dir), std::set<std::string>{"a.txt"});

    crownprep::cli::OutputBatch batch;
    for (const char* name : {"a.txt", "b.txt"})
        ASSERT_TRUE(batch.write(dir / name, [&](const fs::path& p) {
            return geo::write_text_atomically(p, std::string("new ") + name);
        }));
    EXPECT_EQ(read_bytes(dir / "a.txt"), "old a");  // still the old one before the commit
    ASSERT_TRUE(batch.commit());
    EXPECT_EQ(read_bytes(dir / "a.txt"), "new a.txt");
    EXPECT_EQ(read_bytes(dir / "b.txt"), "new b.txt");
    EXPECT_EQ((listing(dir)), (std::set<std::string>{"a.txt", "b.txt"}));
}

TEST(OutputBatch, AMissingFolderIsAnIoError) {
    crownprep::cli::OutputBatch batch;
    const fs::path target = temp_dir("output_batch_missing") / "no" / "x.txt";
    auto w = batch.write(target, [](const fs::path&) -> geo::Result<void> { return {}; });
    ASSERT_FALSE(w);
    EXPECT_EQ(w.error().code, geo::ErrorCode::Io);
}

#include <cstdio>
#include <cstdlib>
#include <system_error>

#include "app/case/sample_case.h"
#include "app/cli/args.h"
#include "app/cli/commands.h"

namespace crownprep::cli {
namespace fs = std::filesystem;

namespace {

void print_summary(const app::SampleCaseSummary& s) {
    std::printf(
        "{\n  \"case\": \"%s\",\n  \"tooth_triangles\": %zu,\n  \"scan_triangles\": %zu,\n"
        "  \"cbct_dims\": [%d, %d, %d],\n  \"voxel_mm\": %.3f\n}\n",
        s.case_file.string().c_str(), s.tooth_triangles, s.scan_triangles, s.cbct_dims[0],
        s.cbct_dims[1], s.cbct_dims[2], s.voxel_mm);
}

}  // namespace

int sample_command(const Args& args) {
    const char* usage =
        "usage: crownprep sample --out DIR [--seed N] [--force]\n"
        "  Generates a mandibular first molar case with ground truth into DIR:\n"
        "    tooth_truth.stl  the whole tooth (crown, two roots), closed, scan frame\n"
        "    scan.stl         the dental model scan: crown + gingiva (+ neighbour stumps), open\n"
        "    cbct/            a CBCT DICOM series of the tooth in its bone, in its own frame\n"
        "    truth.json       ct_to_scan, margin, axis, landmarks, voxel_mm\n"
        "    case.json        a case naming these inputs, with picks placed near the truth\n"
        "  --seed N   morphology and noise seed (default 1); each seed is a different tooth\n"
        "  --force    replace DIR if it is not empty";
    auto parsed = parse_args(args, {"--out", "--seed"}, {"--help", "--force"});
    if (!parsed) return fail("sample", parsed.error().message + "\n" + usage, kExitUsage);
    if (parsed->has("--help")) {
        std::puts(usage);
        return kExitOk;
    }
    if (!parsed->get("--out") || !parsed->positional.empty()) {
        std::fprintf(stderr, "%s\n", usage);
        return kExitUsage;
    }
    unsigned long long seed = 1;
    if (auto s = parsed->get("--seed")) {
        auto v = parse_count(*s, "--seed");
        if (!v) return fail("sample", v.error().message, kExitUsage);
        seed = *v;
    }
    const fs::path out = *parsed->get("--out");
    std::error_code ec;
    // --force replaces the folder as a whole: only an earlier sample (or an empty folder), never
    // a folder of the user's files given by mistake.
    if (parsed->has("--force") && fs::is_directory(out, ec) && !fs::is_empty(out, ec) &&
        !(fs::is_regular_file(out / "truth.json", ec) &&
          fs::is_regular_file(out / "case.json", ec)))
        return fail("sample",
                    "--out '" + out.string() +
                        "' is a folder of other files (no truth.json and case.json of an earlier "
                        "sample): --force replaces only an earlier sample; choose another folder",
                    kExitBadInput);
    auto summary = app::generate_sample_case(out, seed, parsed->has("--force"));
    if (!summary) return fail("sample", summary.error());
    print_summary(*summary);
    return kExitOk;
}

std::string default_sample_dir() {
    fs::path base;
    if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg)
        base = xdg;
    else if (const char* home = std::getenv("HOME"); home && *home)
        base = fs::path(home) / ".cache";
    else
        base = fs::temp_directory_path();
    return (base / "crownprep" / "sample-seed-1").string();
}

std::string ensure_default_sample() {
    const fs::path dir = default_sample_dir();
    std::error_code ec;
    if (app::is_current_sample(dir)) return (dir / "case.json").string();
    if (fs::is_regular_file(dir / "case.json", ec))
        std::fprintf(stderr,
                     "crownprep: the cached sample in %s is from an older version; regenerating\n",
                     dir.string().c_str());
    std::fprintf(stderr, "crownprep: generating the built-in sample case into %s ...\n",
                 dir.string().c_str());
    auto summary = app::generate_sample_case(dir, 1, /*overwrite=*/true);
    if (!summary) {
        std::fprintf(stderr, "crownprep: cannot generate the sample case: %s\n",
                     summary.error().message.c_str());
        return {};
    }
    return summary->case_file.string();
}

}  // namespace crownprep::cli

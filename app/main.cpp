// crownprep: the one user-facing executable. No subcommand (or `gui`) opens the window; the other
// subcommands are headless. Exceptions stop here: one stderr line and an exit code.

#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "app/cli/args.h"
#include "app/cli/commands.h"
#include "app/cli/time_limit.h"
#ifdef CROWNPREP_HAVE_GUI
#include "app/gui/gui_commands.h"
#endif

namespace {

void print_usage() {
    std::puts(
        "crownprep - viewer-planner for full-crown tooth preparation\n"
        "\n"
        "usage: crownprep [SUBCOMMAND] [ARGS]\n"
        "\n"
        "  (none)                       open the window on the built-in sample case\n"
        "  gui [CASE.json|MESH...]      open the window on a case or on meshes\n"
        "  render CASE.json|MESH --out PNG [--size WxH] [--view iso|occlusal|buccal|lingual|mesial|distal]\n"
        "                               draw the scene offscreen to a PNG\n"
        "  info FILE                    JSON summary of a mesh\n"
        "  sample --out DIR [--seed N]  generate a sample lower-first-molar case with ground truth\n"
        "  case check CASE.json | case params\n"
        "                               validate a case file; list the parameters and presets\n"
        "  reconstruct --dicom DIR --out TOOTH.stl [--seed X,Y,Z] [--iso HU] [--smooth N]\n"
        "                               iso-surface + segmentation of the tooth from a CBCT series\n"
        "  register --moving CT.stl --fixed SCANCROWN.stl --moving-points \"x,y,z;...\" --fixed-points \"...\" --out T.json\n"
        "                               landmark alignment + ICP (CT tooth onto scan crown)\n"
        "  fuse --ct CT.stl --scan SCANCROWN.stl --transform T.json --out FUSED.stl\n"
        "                               Laplacian fusion: scan-accurate crown on CT roots\n"
        "  margin --mesh MESH --points \"x,y,z;...\" --out MARGIN.json [--crown OUT.stl] [--rest OUT.stl]\n"
        "                               gingival margin by heuristic search, and the cut along it\n"
        "  axis --mesh MESH [--origin x,y,z] --out AXIS.json [--layers N]\n"
        "                               long axis from geodesic layers\n"
        "  design --tooth FUSED.stl --margin MARGIN.json --axis AXIS.json --out PREP.stl [--preset NAME]\n"
        "         [--occlusal MM --shoulder MM --convergence DEG ...]\n"
        "                               parametric full-crown preparation\n"
        "  evaluate --before ORIGINAL.stl --after PREP.stl --out METRICS.json [--axis A] [--design D]\n"
        "                               measure a preparation (occlusal depth, shoulder, convergence)\n"
        "  study --out DIR [--cases 20] [--seed S] [--real DIR]\n"
        "                               the paper's accuracy study (Tables 1-6) on sample and real teeth\n"
        "  laser --before ORIGINAL.stl --after PREP.stl --axis AXIS.json --out PATH.json\n"
        "                               plan the laser path and its time\n"
        "  ablate --tooth ORIGINAL.stl --path PATH.json --out RESULT.stl [--design PREP.stl] [--report R.json]\n"
        "                               simulate the ablation; residual and over-ablation\n"
        "  run CASE.json --out DIR [--until STAGE]\n"
        "                               the whole plan of a case, headless; every result into DIR\n"
        "\n"
        "Run 'crownprep SUBCOMMAND --help' for the options of one subcommand.\n"
        "Every subcommand but gui stops after its time limit: 600 s (study: 3600 s), or\n"
        "--time-limit SECONDS (or CROWNPREP_TIME_LIMIT; 0 = none); it then removes what it was\n"
        "writing and leaves the files that were there unchanged.\n"
        "Exit codes: 0 ok, 1 usage error, 2 bad input, 3 algorithm failure, 4 time limit.");
}

int dispatch(const std::string& command, const crownprep::cli::Args& args) {
    using namespace crownprep::cli;
    if (command == "info") return info_command(args);
    if (command == "sample") return sample_command(args);
    if (command == "case") return case_command(args);
    if (command == "reconstruct") return reconstruct_command(args);
    if (command == "register") return register_command(args);
    if (command == "fuse") return fuse_command(args);
    if (command == "margin") return margin_command(args);
    if (command == "axis") return axis_command(args);
    if (command == "design") return design_command(args);
    if (command == "evaluate") return evaluate_command(args);
    if (command == "study") return study_command(args);
    if (command == "laser") return laser_command(args);
    if (command == "ablate") return ablate_command(args);
    if (command == "run") return run_command(args);
#ifdef CROWNPREP_HAVE_GUI
    if (command == "gui") return crownprep::gui::gui_command(args);
    if (command == "render") return crownprep::gui::render_command(args);
#else
    if (command == "gui" || command == "render") {
        std::fprintf(stderr, "crownprep: this build has no GUI (CROWNPREP_BUILD_GUI=OFF)\n");
        return kExitUsage;
    }
#endif
    if (command == "--help" || command == "-h" || command == "help") {
        print_usage();
        return kExitOk;
    }
    if (command == "--version") {
        std::puts("crownprep 0.1.0");
        return kExitOk;
    }
    std::fprintf(stderr, "crownprep: unknown subcommand '%s' (try 'crownprep --help')\n",
                 command.c_str());
    return kExitUsage;
}

}  // namespace

int main(int argc, char** argv) {
    try {
        if (argc < 2) {
#ifdef CROWNPREP_HAVE_GUI
            return crownprep::gui::gui_command({});
#else
            print_usage();
            return crownprep::cli::kExitUsage;
#endif
        }
        const std::string command = argv[1];
        crownprep::cli::Args args(argv + 2, argv + argc);
        // Every headless command runs under a time limit (time_limit.h); the window has none
        // unless one is asked for.
        auto limit = crownprep::cli::take_time_limit(args, command);
        if (!limit)
            return crownprep::cli::fail(command, limit.error().message,
                                        crownprep::cli::kExitUsage);
        const crownprep::cli::TimeLimit watchdog(*limit, command);
        return dispatch(command, args);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "crownprep: internal error: %s\n", e.what());
        return crownprep::cli::kExitFailure;
    }
}

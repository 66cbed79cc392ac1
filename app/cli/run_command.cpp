// crownprep run: the whole plan of a case, headless, with progress; every result into a folder.

#include <cstdio>
#include <sstream>
#include <string>

#include "app/case/pipeline.h"
#include "app/case/stages.h"
#include "app/cli/args.h"
#include "app/cli/commands.h"

namespace crownprep::cli {

namespace {

std::string stage_list() {
    std::string s;
    for (app::StageId id : app::all_stages())
        s += std::string(s.empty() ? "" : ", ") + app::stage_key(id);
    return s;
}

}  // namespace

int run_command(const Args& args) {
    const std::string usage =
        "usage: crownprep run CASE.json --out DIR [--until STAGE] [--set KEY=VALUE,...] [--force]\n"
        "                     [--quiet]\n"
        "  Runs the case's plan headless, stage by stage, and writes every result into DIR:\n"
        "  ct_tooth.stl (+ ct_pulp.stl), margin.json, scan_crown.stl, gingiva.stl, "
        "ct_to_scan.json,\n"
        "  fused_tooth.stl (+ pulp.stl), axis.json, clinical_crown.stl, root.stl, and run.json\n"
        "  (per stage: status, seconds, figures, files). DIR must be new, empty or an earlier\n"
        "  result folder; it is replaced as a whole.\n"
        "  --until STAGE   stop after STAGE (" +
        stage_list() +
        ");\n"
        "                  every stage up to it must then succeed\n"
        "  --set K=V,...   override parameters for this run (see 'crownprep case params')\n"
        "  --force         recompute stages whose saved results are current\n"
        "  --quiet         no progress lines on stderr\n"
        "  exit codes: 0 ok, 1 usage, 2 bad input (case, a missing pick), 3 a stage failed";
    auto parsed = parse_args(args, {"--out", "--until", "--set"}, {"--help", "--force", "--quiet"});
    if (!parsed) return fail("run", parsed.error().message + "\n" + usage, kExitUsage);
    if (parsed->has("--help")) {
        std::puts(usage.c_str());
        return kExitOk;
    }
    if (parsed->positional.size() != 1 || !parsed->get("--out"))
        return fail("run", "give CASE.json and --out DIR\n" + usage, kExitUsage);
    app::PipelineOptions options;
    options.force = parsed->has("--force");
    if (auto u = parsed->get("--until")) {
        options.until = app::find_stage(*u);
        if (!options.until)
            return fail("run", "--until: unknown stage '" + *u + "' (" + stage_list() + ")",
                        kExitUsage);
    }
    std::vector<std::string> warnings;
    auto plan = app::open_plan(parsed->positional[0], &warnings);
    if (!plan) return fail("run", plan.error());
    for (const auto& w : warnings) std::fprintf(stderr, "crownprep run: warning: %s\n", w.c_str());
    if (auto set = parsed->get("--set")) {
        std::stringstream ss(*set);
        std::string item;
        while (std::getline(ss, item, ',')) {
            const auto eq = item.find('=');
            const app::ParameterSpec* spec =
                eq == std::string::npos ? nullptr : app::find_parameter(item.substr(0, eq));
            if (!spec)
                return fail("run", "--set: '" + item + "' is not KEY=VALUE of a known parameter",
                            kExitUsage);
            geo::Result<void> ok;
            plan->edit([&](app::Case& c) { ok = c.parameters.set(spec->id, item.substr(eq + 1)); });
            if (!ok) return fail("run", "--set: " + ok.error().message, kExitUsage);
        }
    }
    const std::filesystem::path out = *parsed->get("--out");
    const auto& in = plan->doc().inputs;
    if (auto ok = check_output_folder("--out", out,
                                      {{"CASE.json", parsed->positional[0]},
                                       {"inputs.scan", in.scan},
                                       {"inputs.cbct", in.cbct},
                                       {"inputs.ct_mesh", in.ct_mesh},
                                       {"inputs.tooth", in.tooth},
                                       {"inputs.truth", in.truth}});
        !ok)
        return fail("run", ok.error());

    const bool quiet = parsed->has("--quiet");
    options.on_stage = [&](app::StageId s) {
        if (!quiet)
            std::fprintf(stderr, "crownprep run: [%zu/%zu] %s ...\n", app::index(s) + 1,
                         app::kStageCount, app::stage_title(s));
    };
    const auto reports = app::run_pipeline(*plan, options);
    int code = kExitOk;
    for (const auto& r : reports) {
        if (!quiet || r.status == app::StageStatus::Failed)
            std::fprintf(stderr, "crownprep run: %-14s %-8s %7.2f s%s%s\n", app::stage_key(r.stage),
                         app::to_string(r.status), r.seconds, r.message.empty() ? "" : "  ",
                         r.message.c_str());
        for (const auto& w : r.warnings)
            std::fprintf(stderr, "crownprep run:   warning: %s\n", w.c_str());
        if (r.status == app::StageStatus::Failed) code = kExitFailure;
        if (r.status == app::StageStatus::Skipped && options.until && code == kExitOk)
            code = kExitBadInput;
    }
    if (auto w = app::write_results(*plan, out, reports); !w) return fail("run", w.error());
    if (!quiet) std::fprintf(stderr, "crownprep run: results in %s\n", out.string().c_str());
    return code;
}

}  // namespace crownprep::cli

// crownprep axis: the tooth's long axis from geodesic layers.

#include <cstdio>
#include <string>

#include <nlohmann/json.hpp>

#include "app/cli/args.h"
#include "app/cli/commands.h"
#include "geometry/axis/long_axis.h"
#include "geometry/io/atomic_file.h"
#include "geometry/io/mesh_io.h"

namespace crownprep::cli {

int axis_command(const Args& args) {
    const char* usage =
        "usage: crownprep axis --mesh MESH --origin x,y,z --out AXIS.json [--layers N]\n"
        "  Long axis of a tooth: geodesic distance (heat method) from the origin pick on the crown,\n"
        "  stratified into N layers (default 10), a line fitted through the layer centres, pointing\n"
        "  occlusally. Writes AXIS.json = {\"origin\": [x,y,z], \"direction\": [x,y,z]} (mm, unit).\n"
        "  exit codes: 0 ok, 1 usage, 2 bad input (file, origin), 3 algorithm failure";
    auto parsed = parse_args(args, {"--mesh", "--origin", "--out", "--layers"}, {"--help"});
    if (!parsed) return fail("axis", parsed.error().message + "\n" + usage, kExitUsage);
    if (parsed->has("--help")) {
        std::puts(usage);
        return kExitOk;
    }
    if (!parsed->get("--mesh") || !parsed->get("--origin") || !parsed->get("--out") || !parsed->positional.empty())
        return fail("axis", std::string("--mesh, --origin and --out are required\n") + usage, kExitUsage);
    auto o = parse_xyz(*parsed->get("--origin"), "--origin");
    if (!o) return fail("axis", o.error().message, kExitUsage);
    geo::AxisOptions options;
    if (auto l = parsed->get("--layers")) {
        auto n = parse_count(*l, "--layers");
        if (!n) return fail("axis", n.error().message, kExitUsage);
        if (*n < 2 || *n > 1000) return fail("axis", "--layers must be between 2 and 1000", kExitUsage);
        options.layers = static_cast<int>(*n);
    }
    auto mesh = geo::read_mesh(*parsed->get("--mesh"));
    if (!mesh) {
        const int code = mesh.error().code == geo::ErrorCode::Internal ? kExitFailure : kExitBadInput;
        return fail("axis", mesh.error().message, code);
    }
    auto axis = geo::long_axis_from_geodesics(*mesh, Eigen::Vector3d((*o)[0], (*o)[1], (*o)[2]), options);
    if (!axis) {
        const int code = axis.error().code == geo::ErrorCode::InvalidInput ? kExitBadInput : kExitFailure;
        return fail("axis", axis.error().message, code);
    }
    nlohmann::json j;
    j["origin"] = {axis->origin.x(), axis->origin.y(), axis->origin.z()};
    j["direction"] = {axis->direction.x(), axis->direction.y(), axis->direction.z()};
    j["layers"] = options.layers;
    j["fit_rms_mm"] = axis->rms_mm;
    auto written = geo::write_text_atomically(*parsed->get("--out"), j.dump(1) + "\n");
    if (!written) return fail("axis", written.error().message, kExitBadInput);
    std::printf("%s\n", j.dump().c_str());
    return kExitOk;
}

}  // namespace crownprep::cli

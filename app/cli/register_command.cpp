// crownprep register: landmark alignment + ICP of a moving mesh (CT tooth) onto a fixed one (scan
// crown).

#include <nlohmann/json.hpp>

#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "app/cli/args.h"
#include "app/cli/commands.h"
#include "geometry/io/atomic_file.h"
#include "geometry/io/mesh_io.h"
#include "geometry/registration/align_icp.h"
#include "geometry/registration/align_landmarks.h"
#include "geometry/spatial/bvh.h"

namespace crownprep::cli {

namespace {

const char* kUsage =
    "usage: crownprep register --moving CT.stl --fixed SCANCROWN.stl --moving-points "
    "\"x,y,z;...\"\n"
    "                          --fixed-points \"x,y,z;...\" --out T.json [--aligned OUT.stl]\n"
    "                          [--point-to-point] [--trim F] [--max-distance MM]\n"
    "                          [--moving-onto-fixed] [--no-offset]\n"
    "  Aligns MOVING onto FIXED: least-squares fit of the picked point pairs (>= 3, mm, in the\n"
    "  same order on both, each within 2 mm of its mesh), then ICP. T.json: {\"matrix\": 4x4\n"
    "  row-major moving->fixed, \"rms_mm\", \"iterations\", \"overlap\", \"converged\",\n"
    "  \"icp_direction\", \"normal_offset_mm\", \"landmark_rms_mm\", \"landmark_residuals_mm\"}.\n"
    "  ICP pairs FIXED's points (the partial surface: the scan crown) with MOVING's surface (the\n"
    "  whole CT tooth) and inverts the result, since every crown point has its counterpart on the\n"
    "  tooth while the tooth's roots have none on the crown; and it estimates one offset of\n"
    "  MOVING's surface along its normals (\"normal_offset_mm\"; a CT iso-surface lies a few\n"
    "  hundredths of a mm inside or outside the true one), which would otherwise shift the crown.\n"
    "  --aligned OUT.stl    also write MOVING transformed into the fixed frame\n"
    "  --point-to-point     point-to-point ICP instead of point-to-plane (no offset estimate)\n"
    "  --trim F             keep the closest fraction F of pairs (default 1)\n"
    "  --max-distance MM    reject ICP pairs farther apart (default 2.5)\n"
    "  --moving-onto-fixed  pair MOVING's points with FIXED instead (the older way; use --trim\n"
    "                       about 0.6-0.8 when MOVING has much that FIXED lacks)\n"
    "  --no-offset          do not estimate the surface offset";

geo::Result<std::vector<Eigen::Vector3d>> parse_points(const std::string& text,
                                                       const std::string& what) {
    std::vector<Eigen::Vector3d> pts;
    std::stringstream ss(text);
    std::string item;
    int k = 0;
    while (std::getline(ss, item, ';')) {
        ++k;
        if (item.find_first_not_of(" \t") == std::string::npos) continue;
        auto p = parse_xyz(item, what + " point " + std::to_string(k));
        if (!p) return p.error();
        pts.emplace_back((*p)[0], (*p)[1], (*p)[2]);
    }
    return pts;
}

geo::Result<double> parse_number(const std::string& text, const std::string& what, double lo,
                                 double hi) {
    char* end = nullptr;
    const double v = std::strtod(text.c_str(), &end);
    if (text.empty() || end != text.c_str() + text.size() || !(v >= lo && v <= hi))
        return geo::make_error(geo::ErrorCode::InvalidInput,
                               what + " must be a number in [" + std::to_string(lo) + ", " +
                                   std::to_string(hi) + "], got '" + text + "'");
    return v;
}

// Picks farther than this from their mesh are refused (as the margin and axis picks are): a point
// in the air means another frame, other units or a typo, and the landmark fit would still "work".
constexpr double kMaxPickDistanceMm = 2.0;

geo::Result<void> check_on_surface(const std::vector<Eigen::Vector3d>& picks,
                                   const geo::TriMesh& mesh, const std::string& what,
                                   const std::string& file) {
    const geo::TriangleBvh bvh(mesh);
    for (std::size_t i = 0; i < picks.size(); ++i) {
        const auto cp = bvh.closest_point(picks[i]);
        if (!cp || cp->distance > kMaxPickDistanceMm) {
            char text[256];
            std::snprintf(text, sizeof text,
                          "%s point %zu (%.3f, %.3f, %.3f) is %.2f mm from the surface of '%s' "
                          "(at most %.0f mm); pick points on that mesh, in its frame",
                          what.c_str(), i + 1, picks[i].x(), picks[i].y(), picks[i].z(),
                          cp ? cp->distance : 0.0, file.c_str(), kMaxPickDistanceMm);
            return geo::make_error(geo::ErrorCode::InvalidInput, text);
        }
    }
    return {};
}

int exit_code_for(geo::ErrorCode c) {
    return c == geo::ErrorCode::Io || c == geo::ErrorCode::InvalidInput ||
                   c == geo::ErrorCode::Unsupported
               ? kExitBadInput
               : kExitFailure;
}

}  // namespace

int register_command(const Args& args) {
    auto parsed = parse_args(args,
                             {"--moving", "--fixed", "--moving-points", "--fixed-points", "--out",
                              "--aligned", "--trim", "--max-distance"},
                             {"--help", "--point-to-point", "--moving-onto-fixed", "--no-offset"});
    if (!parsed) return fail("register", parsed.error().message + "\n" + kUsage, kExitUsage);
    if (parsed->has("--help")) {
        std::puts(kUsage);
        return kExitOk;
    }
    for (const char* req : {"--moving", "--fixed", "--moving-points", "--fixed-points", "--out"})
        if (!parsed->get(req))
            return fail("register", std::string("missing ") + req + "\n" + kUsage, kExitUsage);
    if (!parsed->positional.empty())
        return fail("register",
                    "unexpected argument '" + parsed->positional.front() + "'\n" + kUsage,
                    kExitUsage);

    geo::IcpOptions icp;
    icp.exact_closest_point = true;  // CT and scan are tessellated differently
    if (parsed->has("--point-to-point")) icp.metric = geo::IcpMetric::PointToPoint;
    if (auto t = parsed->get("--trim")) {
        auto v = parse_number(*t, "--trim", 0.01, 1.0);
        if (!v) return fail("register", v.error().message, kExitUsage);
        icp.trim_fraction = *v;
    }
    if (auto t = parsed->get("--max-distance")) {
        auto v = parse_number(*t, "--max-distance", 1e-3, 1e3);
        if (!v) return fail("register", v.error().message, kExitUsage);
        icp.max_pair_distance_mm = *v;
    }
    auto mp = parse_points(*parsed->get("--moving-points"), "--moving-points");
    if (!mp) return fail("register", mp.error().message, kExitUsage);
    auto fp = parse_points(*parsed->get("--fixed-points"), "--fixed-points");
    if (!fp) return fail("register", fp.error().message, kExitUsage);

    auto moving = geo::read_mesh(*parsed->get("--moving"));
    if (!moving)
        return fail("register", moving.error().message, exit_code_for(moving.error().code));
    auto fixed = geo::read_mesh(*parsed->get("--fixed"));
    if (!fixed) return fail("register", fixed.error().message, exit_code_for(fixed.error().code));

    if (auto ok = check_on_surface(*mp, *moving, "--moving-points", *parsed->get("--moving")); !ok)
        return fail("register", ok.error().message, kExitBadInput);
    if (auto ok = check_on_surface(*fp, *fixed, "--fixed-points", *parsed->get("--fixed")); !ok)
        return fail("register", ok.error().message, kExitBadInput);

    geo::LandmarkReport lm;
    auto initial = geo::align_landmarks(*mp, *fp, &lm);
    if (!initial) return fail("register", "landmarks: " + initial.error().message, kExitBadInput);
    const bool fixed_onto_moving = !parsed->has("--moving-onto-fixed");
    icp.estimate_normal_offset = fixed_onto_moving && icp.metric == geo::IcpMetric::PointToPlane &&
                                 !parsed->has("--no-offset");
    auto r = fixed_onto_moving ? geo::align_icp(*fixed, *moving, initial->inverse(), icp)
                               : geo::align_icp(*moving, *fixed, *initial, icp);
    if (!r) return fail("register", "ICP: " + r.error().message, exit_code_for(r.error().code));
    if (fixed_onto_moving) r->moving_to_fixed = r->moving_to_fixed.inverse();

    nlohmann::json j;
    const Eigen::Matrix4d M = r->moving_to_fixed.matrix();
    j["matrix"] = nlohmann::json::array();
    for (int i = 0; i < 4; ++i) j["matrix"].push_back({M(i, 0), M(i, 1), M(i, 2), M(i, 3)});
    j["rms_mm"] = r->rms_mm;
    j["iterations"] = r->iterations;
    j["overlap"] = r->overlap;
    j["converged"] = r->converged;
    j["icp_direction"] = fixed_onto_moving ? "fixed onto moving" : "moving onto fixed";
    j["normal_offset_mm"] = r->normal_offset_mm;
    j["landmark_rms_mm"] = lm.rms_mm;
    j["landmark_residuals_mm"] = lm.residuals_mm;
    const std::string text = j.dump(2) + "\n";
    if (auto w = geo::write_text_atomically(*parsed->get("--out"), text); !w)
        return fail("register", w.error().message, kExitBadInput);
    if (auto out = parsed->get("--aligned")) {
        geo::TriMesh aligned = *moving;
        for (auto v : aligned.vertices())
            aligned.set_point(v,
                              geo::to_point(r->moving_to_fixed * geo::to_eigen(aligned.point(v))));
        aligned.update_normals();
        if (auto w = geo::write_mesh(*out, aligned); !w)
            return fail("register", w.error().message, kExitBadInput);
    }
    std::fputs(text.c_str(), stdout);
    if (!r->converged)
        std::fprintf(
            stderr,
            "crownprep register: warning: ICP stopped at %d iterations without converging\n",
            r->iterations);
    return kExitOk;
}

}  // namespace crownprep::cli

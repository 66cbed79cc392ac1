// `crownprep margin --propose`: the automatic margin from a hint on the crown, on a sample scan.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <array>
#include <cstdio>
#include <fstream>

#include "app/run_crownprep.h"
#include "fixtures/fixtures.h"
#include "geometry/io/mesh_io.h"
#include "geometry/sample/molar.h"

namespace {

namespace fs = std::filesystem;
using namespace crownprep;

/// crownprep ARGUMENTS; its exit status, and its output in `out` when given.
int run(const std::string& arguments, std::string* out = nullptr) {
    auto r = clitest::run_crownprep(arguments);
    if (out) *out = r.out;
    return r.exit_code;
}

TEST(MarginProposeCli, ProposesTheMarginFromAHintOnTheCrown) {
    const fs::path dir = fixtures::temp_dir("margin_propose");
    auto anatomy = geo::make_molar(geo::molar_params_from_seed(2));
    ASSERT_TRUE(anatomy) << anatomy.error().message;
    auto scan = geo::make_scan(*anatomy, {});
    ASSERT_TRUE(scan) << scan.error().message;
    ASSERT_TRUE(geo::write_mesh(dir / "scan.stl", *scan));
    // A hint near the central fossa (within the 2 mm the tracer allows from the surface).
    const Eigen::Vector3d on_crown = anatomy->axis_origin + 4.5 * anatomy->axis_direction;
    char h[96];
    std::snprintf(h, sizeof h, "%.4f,%.4f,%.4f", on_crown.x(), on_crown.y(), on_crown.z());
    std::string out;
    ASSERT_EQ(
        run("margin --mesh '" + (dir / "scan.stl").string() + "' --propose " + h + " --out '" +
                (dir / "m.json").string() + "' --crown '" + (dir / "crown.stl").string() + "'",
            &out),
        0)
        << out;
    std::ifstream in(dir / "m.json");
    const auto j = nlohmann::json::parse(in);
    std::vector<Eigen::Vector3d> loop;
    for (const auto& p : j["points"])
        loop.emplace_back(p[0].get<double>(), p[1].get<double>(), p[2].get<double>());
    ASSERT_GT(loop.size(), 100u);
    double sum = 0;
    for (const auto& p : loop)
        sum += fixtures::distance_to_closed_polyline(p, anatomy->gingival_margin);
    EXPECT_LT(sum / static_cast<double>(loop.size()), 0.05)
        << "proposed margin vs the true margin (mm)";
    EXPECT_TRUE(fs::exists(dir / "crown.stl"));

    // A hint far from the scan is refused and writes nothing.
    EXPECT_EQ(run("margin --mesh '" + (dir / "scan.stl").string() + "' --propose 80,0,0 --out '" +
                      (dir / "far.json").string() + "'",
                  &out),
              2);
    EXPECT_NE(out.find("from the mesh"), std::string::npos) << out;
    EXPECT_FALSE(fs::exists(dir / "far.json"));
    // --points and --propose together are a usage error.
    EXPECT_EQ(run("margin --mesh '" + (dir / "scan.stl").string() +
                  "' --propose 0,0,0 --points '1,2,3' --out x.json"),
              1);
}

}  // namespace

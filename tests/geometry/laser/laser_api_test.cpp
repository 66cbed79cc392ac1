// What the app's stages and the Laser panel rely on: PATH.json out and back in (and its errors),
// the steppable simulator (stepping by passes, layers and time gives what one run gives; the
// clock, progress and fraction removed; only the dirty bricks change), the result mesh,
// REPORT.json, and the simulator's bad-input errors. A small box keeps it fast.

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <memory>
#include <string>
#include <tuple>

#include <nlohmann/json.hpp>

#include "fixtures/fixtures.h"
#include "geometry/core/mesh_info.h"
#include "geometry/core/primitives.h"
#include "geometry/laser/ablation_evaluation.h"
#include "geometry/laser/ablation_simulator.h"
#include "geometry/laser/laser_fixture.h"
#include "geometry/laser/path_json.h"
#include "geometry/laser/plan_laser_path.h"

namespace crownprep {
namespace {

using namespace geo;
using namespace laser_fixture;

/// The small block's job (laser_fixture.h), all dentine, default laser; planned once.
const std::shared_ptr<const LaserPath>& small_path() {
    static const std::shared_ptr<const LaserPath> path = [] {
        LaserPlanOptions po;
        po.material.enamel_thickness_mm = 0.0;
        auto p =
            plan_laser_path(small_original(), small_prepared(), Axis{{0, 0, 0}, {0, 0, 1}}, {}, po);
        EXPECT_TRUE(p) << p.error().message;
        return std::make_shared<const LaserPath>(std::move(*p));
    }();
    return path;
}

TEST(LaserApi, PathJsonRoundTrip) {
    const LaserPath& a = *small_path();
    ASSERT_GT(a.layers.size(), 3u);
    const std::string text = path_to_json(a);
    auto b = path_from_json(text);
    ASSERT_TRUE(b) << b.error().message;
    ASSERT_EQ(b->layers.size(), a.layers.size());
    double worst = 0;
    for (std::size_t l = 0; l < a.layers.size(); ++l) {
        const PathLayer &la = a.layers[l], &lb = b->layers[l];
        EXPECT_EQ(la.passes, lb.passes);
        ASSERT_EQ(la.polylines.size(), lb.polylines.size());
        for (std::size_t k = 0; k < la.polylines.size(); ++k) {
            const PathPolyline &pa = la.polylines[k], &pb = lb.polylines[k];
            EXPECT_EQ(pa.laser, pb.laser);
            EXPECT_EQ(pa.contour, pb.contour);
            EXPECT_EQ(std::tie(pa.first_pass, pa.last_pass, pa.pass_step),
                      std::tie(pb.first_pass, pb.last_pass, pb.pass_step));
            ASSERT_EQ(pa.points.size(), pb.points.size());
            for (std::size_t q = 0; q < pa.points.size(); ++q)
                worst = std::max(worst, (pa.points[q] - pb.points[q]).cwiseAbs().maxCoeff());
        }
    }
    EXPECT_LE(worst, 1e-6);  // written to 1 nm
    EXPECT_NEAR(b->totals.time_s, a.totals.time_s, 1e-6 * a.totals.time_s);
    EXPECT_NEAR(b->totals.length_mm, a.totals.length_mm, 1e-6 * a.totals.length_mm);
    EXPECT_EQ(b->totals.passes, a.totals.passes);
    EXPECT_NEAR(b->volume_mm3, a.volume_mm3, 1e-6);
    EXPECT_DOUBLE_EQ(b->laser.scan_speed_mm_s, a.laser.scan_speed_mm_s);
    EXPECT_DOUBLE_EQ(b->material.dentine.penetration_depth_mm,
                     a.material.dentine.penetration_depth_mm);
}

// Where the finishing jobs start (the robot stops there to scan) travels with the path; a start
// that is not after the last one, or not before the last layer, is refused with where.
TEST(LaserApi, FinishingStartsRoundTripAndBadOnesAreRefused) {
    LaserPath a = *small_path();
    ASSERT_GT(a.layers.size(), 3u);
    EXPECT_EQ(path_to_json(a).find("finishing_starts"), std::string::npos) << "one job: no key";
    a.finishing_starts = {1, 3};
    ASSERT_TRUE(validate_path(a));
    auto b = path_from_json(path_to_json(a));
    ASSERT_TRUE(b) << b.error().message;
    EXPECT_EQ(b->finishing_starts, a.finishing_starts);
    for (const std::vector<int>& bad :
         {std::vector<int>{0}, std::vector<int>{3, 2}, std::vector<int>{2, 2},
          std::vector<int>{int(a.layers.size())}}) {
        LaserPath c = a;
        c.finishing_starts = bad;
        const auto v = validate_path(c);
        ASSERT_FALSE(v) << bad.size();
        EXPECT_NE(v.error().message.find("finishing job"), std::string::npos) << v.error().message;
        // Written anyway, the reader refuses it too.
        EXPECT_FALSE(path_from_json(path_to_json(c)));
    }
    std::string text = path_to_json(a);
    const auto at = text.find("\"finishing_starts\":[1,3]");
    ASSERT_NE(at, std::string::npos);
    text.replace(at, std::string("\"finishing_starts\":[1,3]").size(),
                 "\"finishing_starts\":[1,2.5]");
    const auto r = path_from_json(text);
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("finishing_starts[1]"), std::string::npos)
        << r.error().message;
}

// A molar's job is millions of points: PATH.json is compact, every coordinate (in a [x,y,z] array)
// the shortest decimal of its 1 nm rounding ("2.481939", not "2.4819389999999997", which made the
// file 2.5x larger), and read_path_file reads a file of any size up to its limit (the run's own
// laser_path.json of the sample, 111 MB, was refused at 256 MiB before).
TEST(LaserApi, PathJsonIsCompactAndReadBackFromAFile) {
    const LaserPath& a = *small_path();
    const std::string text = path_to_json(a);
    const auto layers_at = text.find("\"layers\"");
    ASSERT_NE(layers_at, std::string::npos);
    const std::string layers = text.substr(layers_at);
    EXPECT_FALSE(std::regex_search(layers, std::regex(R"([\[,]-?\d+\.\d{7,}[,\]])")))
        << "a long decimal";
    EXPECT_EQ(layers.find("  "), std::string::npos) << "indentation in the layers";
    std::size_t points = 0;
    for (const auto& l : a.layers)
        for (const auto& p : l.polylines) points += p.points.size();
    EXPECT_LT(double(layers.size()) / double(points), 60.0);  // bytes per point, all included

    const std::filesystem::path dir = fixtures::temp_dir("path_file");
    std::ofstream(dir / "PATH.json", std::ios::binary) << text;
    auto b = read_path_file(dir / "PATH.json");
    ASSERT_TRUE(b) << b.error().message;
    EXPECT_EQ(b->layers.size(), a.layers.size());
    // Too big: refused from its size alone (a sparse file, nothing is read).
    std::ofstream(dir / "huge.json") << "{";
    std::filesystem::resize_file(dir / "huge.json", kMaxPathFileBytes + 1);
    auto huge = read_path_file(dir / "huge.json");
    ASSERT_FALSE(huge);
    EXPECT_EQ(huge.error().code, ErrorCode::InvalidInput);
    EXPECT_NE(huge.error().message.find("1024 MiB limit"), std::string::npos)
        << huge.error().message;
    auto missing = read_path_file(dir / "none.json");
    ASSERT_FALSE(missing);
    EXPECT_EQ(missing.error().code, ErrorCode::Io);
    // A damaged file names itself.
    std::ofstream(dir / "cut.json", std::ios::binary) << text.substr(0, text.size() / 2);
    auto cut = read_path_file(dir / "cut.json");
    ASSERT_FALSE(cut);
    EXPECT_NE(cut.error().message.find("cut.json"), std::string::npos) << cut.error().message;
}

TEST(LaserApi, PathJsonBadInputNamesThePlace) {
    const auto fails = [](const std::string& text) {
        auto r = path_from_json(text);
        EXPECT_FALSE(r) << text.substr(0, 80);
        if (r) return std::string();
        EXPECT_EQ(r.error().code, ErrorCode::InvalidInput);
        return r.error().message;
    };
    EXPECT_FALSE(fails("not json {").empty());
    EXPECT_FALSE(fails("[]").empty());
    EXPECT_FALSE(fails(R"({"format": "something-else", "version": 1, "layers": []})").empty());
    const std::string good = path_to_json(*small_path());
    // A point with two coordinates in the first polyline of the first layer.
    std::string two = good;
    const auto at = two.find("\"points\"");
    ASSERT_NE(at, std::string::npos);
    const auto open = two.find("[[", at);
    const auto close = two.find(']', open);
    two.replace(open, close - open + 1, "[[1, 2]");
    const std::string msg = fails(two);
    EXPECT_NE(msg.find("layers[0]"), std::string::npos) << msg;
    EXPECT_NE(msg.find("points[0]"), std::string::npos) << msg;
    // Passes out of the layer's range. (The file is compact: the search once looked for
    // "passes": [ with a space, never matched, and the check never ran.)
    std::string passes = good;
    const std::string range = "\"passes\":[";
    const auto pa = passes.find(range);
    ASSERT_NE(pa, std::string::npos);
    passes.replace(pa, range.size(), range + "999,");
    EXPECT_FALSE(fails(passes).empty());
}

/// The same document with every object's members in reverse order.
nlohmann::ordered_json reversed_members(const nlohmann::ordered_json& j) {
    if (j.is_array()) {
        nlohmann::ordered_json out = nlohmann::ordered_json::array();
        for (const auto& e : j) out.push_back(reversed_members(e));
        return out;
    }
    if (!j.is_object()) return j;
    std::vector<std::pair<std::string, nlohmann::ordered_json>> members;
    for (auto it = j.begin(); it != j.end(); ++it)
        members.emplace_back(it.key(), reversed_members(it.value()));
    nlohmann::ordered_json out = nlohmann::ordered_json::object();
    for (auto it = members.rbegin(); it != members.rend(); ++it) out[it->first] = it->second;
    return out;
}

// JSON members have no order: a file written elsewhere may give the layers before the parameters
// and a polyline's points before its passes. What depends on another member (a layer's default
// speed on the parameters, a polyline's pass range on its layer's passes) still comes out right,
// and an out-of-range pass range found only at the layer's end still names its polyline.
TEST(LaserApi, PathJsonMembersMayComeInAnyOrder) {
    const LaserPath& a = *small_path();
    auto doc = nlohmann::ordered_json::parse(path_to_json(a));
    // A layer without its own speed takes the parameters' (here a changed one, written last).
    doc["parameters"]["scan_speed_mm_s"] = 1234.0;
    doc["layers"][0].erase("mark_speed_mm_s");
    auto back = path_from_json(reversed_members(doc).dump());
    ASSERT_TRUE(back) << back.error().message;
    EXPECT_EQ(nlohmann::ordered_json::parse(path_to_json(a)).begin().key(), "format");
    ASSERT_EQ(back->layers.size(), a.layers.size());
    EXPECT_DOUBLE_EQ(back->layers[0].mark_speed_mm_s, 1234.0);
    EXPECT_DOUBLE_EQ(back->layers[1].mark_speed_mm_s, a.layers[1].mark_speed_mm_s);
    for (std::size_t l = 0; l < a.layers.size(); ++l) {
        ASSERT_EQ(back->layers[l].polylines.size(), a.layers[l].polylines.size());
        EXPECT_EQ(back->layers[l].passes, a.layers[l].passes);
        for (std::size_t k = 0; k < a.layers[l].polylines.size(); ++k) {
            const PathPolyline &pa = a.layers[l].polylines[k], &pb = back->layers[l].polylines[k];
            EXPECT_EQ(std::tie(pa.first_pass, pa.last_pass, pa.pass_step, pa.laser, pa.contour),
                      std::tie(pb.first_pass, pb.last_pass, pb.pass_step, pb.laser, pb.contour));
            ASSERT_EQ(pa.points.size(), pb.points.size());
        }
    }
    // A pass range beyond its layer's passes, which are read after it.
    auto bad = doc;
    const int passes = bad["layers"][0]["passes"].get<int>();
    bad["layers"][0]["polylines"][1]["passes"] = {1, passes + 1};
    auto refused = path_from_json(reversed_members(bad).dump());
    ASSERT_FALSE(refused);
    EXPECT_NE(refused.error().message.find("layers[0].polylines[1].passes[1]"), std::string::npos)
        << refused.error().message;
    EXPECT_NE(refused.error().message.find("is outside [1, " + std::to_string(passes) + "]"),
              std::string::npos)
        << refused.error().message;
    // A repeated member: the last one counts, as in nlohmann's reading (each must be valid).
    const std::string twice =
        R"({"layers": [{"focus": [0,0,0], "direction": [0,0,-1], "polylines": []}], "layers": []})";
    auto last = path_from_json(twice);
    ASSERT_TRUE(last) << last.error().message;
    EXPECT_TRUE(last->layers.empty());
}

// Each kind of damage names its place and says what was expected.
TEST(LaserApi, PathJsonErrorsNameThePlaceAndTheFault) {
    const std::string good = path_to_json(*small_path());
    const auto message = [](const std::string& text) {
        auto r = path_from_json(text);
        EXPECT_FALSE(r) << text.substr(0, 120);
        return r ? std::string() : r.error().message;
    };
    const auto contains = [](const std::string& msg, const std::string& part) {
        EXPECT_NE(msg.find(part), std::string::npos) << "message: " << msg << "\nwanted: " << part;
    };
    auto doc = nlohmann::ordered_json::parse(good);
    auto with = [&](auto&& edit) {
        auto d = doc;
        edit(d);
        return d.dump();
    };
    contains(message(with([](auto& d) { d["layers"][2]["polylines"][3]["points"][1][2] = "x"; })),
             "layers[2].polylines[3].points[1][2]: expected a number");
    contains(message(with([](auto& d) { d["layers"][1]["passes"] = 2.5; })),
             "layers[1].passes: expected an integer");
    contains(message(with([](auto& d) { d["layers"][1]["polylines"][0]["laser"] = 1; })),
             "layers[1].polylines[0].laser: expected true or false");
    contains(message(with([](auto& d) { d["layers"][0]["polylines"][0]["passes"] = {1}; })),
             "layers[0].polylines[0].passes: expected [first, last] or [first, last, step]");
    contains(message(with([](auto& d) { d["layers"][0].erase("focus"); })),
             "layers[0]: \"focus\" is missing");
    contains(message(with([](auto& d) { d["parameters"]["material"]["enamel"] = 3; })),
             "parameters.material.enamel: expected an object");
    contains(message(with([](auto& d) { d.erase("layers"); })), "\"layers\" is missing");
    contains(message(with([](auto& d) { d["version"] = 2; })), "version: 2 is outside [1, 1]");
    // Broken JSON inside a polyline: the place, and the line and column of the fault.
    std::string broken = good;
    const auto at = broken.find("],[", broken.find("\"points\""));
    ASSERT_NE(at, std::string::npos);
    broken[at + 1] = ';';
    const std::string msg = message(broken);
    contains(msg, "layers[0].polylines[0].points: not valid JSON (line ");
    contains(msg, "expected ',' or ']' after an array element");
}

TEST(LaserApi, SteppingByPassesLayersAndTimeGivesWhatOneRunGives) {
    const auto path = small_path();
    AblationOptions o;
    o.voxel_mm = 0.02;
    auto whole = AblationSimulator::create(small_original(), path, o);
    ASSERT_TRUE(whole) << whole.error().message;
    EXPECT_DOUBLE_EQ(whole->time_s(), 0.0);
    EXPECT_DOUBLE_EQ(whole->removed_mm3(), 0.0);
    EXPECT_FALSE(whole->finished());
    ASSERT_TRUE(whole->run());
    EXPECT_TRUE(whole->finished());
    EXPECT_NEAR(whole->job_time_s(), path->totals.time_s, 1e-9 * path->totals.time_s);

    // By passes.
    auto by_pass = AblationSimulator::create(small_original(), path, o);
    ASSERT_TRUE(by_pass);
    double last_t = 0, last_f = 0;
    int steps = 0;
    while (!by_pass->finished() && steps < 100000) {
        ASSERT_TRUE(by_pass->advance_passes(1));
        EXPECT_GE(by_pass->time_s(), last_t);
        EXPECT_GE(by_pass->fraction_removed(), last_f - 1e-12);
        last_t = by_pass->time_s();
        last_f = by_pass->fraction_removed();
        ++steps;
    }
    EXPECT_EQ(std::uint64_t(steps), path->totals.passes);
    EXPECT_NEAR(by_pass->removed_mm3(), whole->removed_mm3(), 1e-5 * whole->removed_mm3());

    // By time, in uneven steps that cut passes and segments anywhere.
    auto by_time = AblationSimulator::create(small_original(), path, o);
    ASSERT_TRUE(by_time);
    const double total = by_time->job_time_s();
    for (double t = 0.0137 * total; t < total; t += 0.0713 * total) {
        ASSERT_TRUE(by_time->advance_to(t));
        EXPECT_NEAR(by_time->time_s(), t, 1e-9 * total);
        const auto at = by_time->position();
        EXPECT_GE(at.layer, 0);
        EXPECT_LT(at.layer, int(path->layers.size()));
    }
    // Going back is an error; the simulation stays where it was.
    const double now = by_time->time_s();
    auto back = by_time->advance_to(0.5 * now);
    ASSERT_FALSE(back);
    EXPECT_EQ(back.error().code, ErrorCode::InvalidInput);
    EXPECT_DOUBLE_EQ(by_time->time_s(), now);
    EXPECT_FALSE(by_time->advance_to(std::nan("")));
    ASSERT_TRUE(by_time->advance_to(2 * total));  // clamped to the end
    EXPECT_TRUE(by_time->finished());
    EXPECT_NEAR(by_time->removed_mm3(), whole->removed_mm3(), 1e-5 * whole->removed_mm3());
    EXPECT_NEAR(by_time->fraction_removed(), whole->removed_mm3() / path->volume_mm3, 1e-5);

    // By layers.
    auto by_layer = AblationSimulator::create(small_original(), path, o);
    ASSERT_TRUE(by_layer);
    int layers = 0;
    while (!by_layer->finished() && layers < 10000) {
        ASSERT_TRUE(by_layer->advance_layers(1));
        ++layers;
    }
    EXPECT_EQ(layers, int(path->layers.size()));
    EXPECT_NEAR(by_layer->removed_mm3(), whole->removed_mm3(), 1e-5 * whole->removed_mm3());
}

TEST(LaserApi, OnlyDirtyBricksChange) {
    const auto path = small_path();
    AblationOptions o;
    o.voxel_mm = 0.02;
    o.brick_cells = 8;
    auto sim = AblationSimulator::create(small_original(), path, o);
    ASSERT_TRUE(sim) << sim.error().message;
    const auto key = [](const BrickKey& b) { return std::make_tuple(b.i, b.j, b.k); };
    std::map<std::tuple<int, int, int>, MeshArrays> shown;
    const auto all = sim->take_dirty_bricks();
    ASSERT_GT(all.size(), 4u);
    const auto area = [](const MeshArrays& m) {
        double a = 0;
        for (const auto& t : m.triangles)
            a += 0.5 * (m.positions[t[1]] - m.positions[t[0]])
                           .cross(m.positions[t[2]] - m.positions[t[0]])
                           .norm();
        return a;
    };
    double bricks_area = 0;
    for (const BrickKey& b : all) {
        shown[key(b)] = sim->brick_surface(b);
        bricks_area += area(shown[key(b)]);
    }
    EXPECT_TRUE(sim->take_dirty_bricks().empty());  // nothing happened since
    auto whole = sim->surface();
    ASSERT_TRUE(whole) << whole.error().message;
    // The bricks tile the surface: the welded whole has their area to 0.3 % (welding merges the
    // vertices that land on one lattice edge and drops the slivers that collapse; measured
    // 0.08 % on this block).
    EXPECT_NEAR(area(*whole), bricks_area, 3e-3 * bricks_area);

    for (int step = 0; step < 3; ++step) {
        ASSERT_TRUE(sim->advance_layers(1));
        const auto dirty = sim->take_dirty_bricks();
        ASSERT_FALSE(dirty.empty()) << "layer " << step;
        EXPECT_LT(dirty.size(), shown.size() + 64);
        std::map<std::tuple<int, int, int>, bool> is_dirty;
        for (const BrickKey& b : dirty) is_dirty[key(b)] = true;
        // Every brick not listed shows what it showed before.
        for (const auto& [k, mesh] : shown) {
            if (is_dirty.count(k)) continue;
            const MeshArrays now =
                sim->brick_surface({std::get<0>(k), std::get<1>(k), std::get<2>(k)});
            ASSERT_EQ(now.positions.size(), mesh.positions.size());
            for (std::size_t v = 0; v < now.positions.size(); ++v)
                ASSERT_EQ(now.positions[v], mesh.positions[v]);
        }
        for (const BrickKey& b : dirty) shown[key(b)] = sim->brick_surface(b);
    }
}

TEST(LaserApi, ResultMeshIsClosedAndHoldsWhatRemains) {
    const auto path = small_path();
    AblationOptions o;
    o.voxel_mm = 0.02;
    const TriMesh design = small_prepared();
    auto r = simulate_ablation(small_original(), *path, o, &design);
    ASSERT_TRUE(r) << r.error().message;
    auto mesh = build_trimesh(r->surface);
    ASSERT_TRUE(mesh) << mesh.error().message;
    const MeshInfo info = analyze_mesh(*mesh);
    EXPECT_TRUE(info.closed) << info.boundary_edges << " boundary edges";
    // Volume enclosed = original - removed, to the mesh pitch's quantisation of the outline.
    const double original = 3.0 * 3.0 * 1.5;
    ASSERT_TRUE(info.volume_mm3);
    EXPECT_NEAR(*info.volume_mm3, original - r->removed_mm3, 0.02 * original);
    ASSERT_TRUE(r->metrics);
    EXPECT_NEAR(r->metrics->design_removal_mm3, 4.2, 0.02 * 4.2);
    const std::string json = ablation_report_to_json(*r);
    for (const char* field :
         {"\"removed_mm3\"", "\"residual\"", "\"over_ablation\"", "\"design_removal_mm3\"",
          "\"time_s\"", "\"pulses\"", "\"voxel_mm\"", "\"noise\""})
        EXPECT_NE(json.find(field), std::string::npos) << field;
}

TEST(LaserApi, NoisyRobotDoesWorse) {
    const auto path = small_path();
    const TriMesh design = small_prepared();
    AblationOptions o;
    o.voxel_mm = 0.02;
    auto ideal = simulate_ablation(small_original(), *path, o, &design);
    o.noise = RobotNoise{};
    auto noisy = simulate_ablation(small_original(), *path, o, &design);
    ASSERT_TRUE(ideal && noisy);
    EXPECT_GT(noisy->metrics->over_ablation.volume_mm3,
              2 * ideal->metrics->over_ablation.volume_mm3);
    EXPECT_GT(noisy->metrics->over_ablation.max_mm, ideal->metrics->over_ablation.max_mm);
    // Another seed, another result; the same seed, the same.
    o.noise->seed = 2;
    auto other = simulate_ablation(small_original(), *path, o, &design);
    o.noise->seed = 1;
    auto again = simulate_ablation(small_original(), *path, o, &design);
    ASSERT_TRUE(other && again);
    EXPECT_NE(other->metrics->over_ablation.volume_mm3, noisy->metrics->over_ablation.volume_mm3);
    EXPECT_DOUBLE_EQ(again->metrics->over_ablation.volume_mm3,
                     noisy->metrics->over_ablation.volume_mm3);
}

TEST(LaserApi, SimulatorBadInputIsAnError) {
    const auto path = small_path();
    const auto code = [](const auto& r) { return r ? ErrorCode::Internal : r.error().code; };
    EXPECT_EQ(code(AblationSimulator::create(TriMesh{}, path)), ErrorCode::InvalidInput);
    EXPECT_EQ(code(AblationSimulator::create(small_original(), nullptr)), ErrorCode::InvalidInput);
    AblationOptions o;
    o.voxel_mm = 0.0005;
    EXPECT_EQ(code(AblationSimulator::create(small_original(), path, o)), ErrorCode::InvalidInput);
    o.voxel_mm = std::nan("");
    EXPECT_EQ(code(AblationSimulator::create(small_original(), path, o)), ErrorCode::InvalidInput);
    o = {};
    o.noise = RobotNoise{-1.0, 0.1, 1};
    EXPECT_EQ(code(AblationSimulator::create(small_original(), path, o)), ErrorCode::InvalidInput);
    auto broken = std::make_shared<LaserPath>(*path);
    broken->layers[0].passes = 0;
    EXPECT_EQ(code(AblationSimulator::create(small_original(), broken)), ErrorCode::InvalidInput);
    // A point a kilometre away (a hand-edited or corrupted PATH.json): refused by name, not a
    // grid sized to it or a time that overflows.
    auto far = std::make_shared<LaserPath>(*path);
    far->layers[0].polylines[0].points[0].x() = 1e6;
    auto far_sim = AblationSimulator::create(small_original(), far);
    ASSERT_FALSE(far_sim);
    EXPECT_EQ(far_sim.error().code, ErrorCode::InvalidInput);
    EXPECT_NE(far_sim.error().message.find("layer 0, polyline 0, point 0"), std::string::npos)
        << far_sim.error().message;
    auto sim = AblationSimulator::create(small_original(), path);
    ASSERT_TRUE(sim);
    EXPECT_EQ(code(sim->compare(TriMesh{})), ErrorCode::InvalidInput);
}

}  // namespace
}  // namespace crownprep

// Found by the cli_json fuzz harness: a number beyond double's range made nlohmann throw
// out_of_range, which path_from_json did not catch (only parse_error).
TEST(LaserApiFuzzRegression, ANumberTooLargeIsInvalidInputNotAThrow) {
    auto r = crownprep::geo::path_from_json(
        R"({"occlusal_reduction_mm": 1.5, "convergnce_deg": 42949671e308}})");
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, crownprep::geo::ErrorCode::InvalidInput);
    EXPECT_NE(r.error().message.find("PATH.json"), std::string::npos) << r.error().message;
}

namespace crownprep::geo {
namespace {

TEST(EvaluateAblationResult, TheLatticeNoiseIsAPitchOverRootTwelveAndBrokenInputIsRefused) {
    EXPECT_NEAR(lattice_noise_mm(0.04), 0.04 / std::sqrt(12.0), 1e-15);
    // No "before" surface (a simulator that held no tooth): refused, not measured as nothing.
    auto after = build_trimesh(make_icosphere(2, 3.0));
    ASSERT_TRUE(after);
    auto ev = evaluate_ablation_result(MeshArrays{}, *after, 0.04);
    ASSERT_FALSE(ev);
    EXPECT_EQ(ev.error().code, ErrorCode::InvalidInput) << ev.error().message;
}

}  // namespace
}  // namespace crownprep::geo

#include "geometry/cut/cut_along_polyline.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <numbers>

#include "fixtures/fixtures.h"
#include "geometry/spatial/bvh.h"

namespace crownprep::geo {
namespace {

double area(const TriMesh& m) {
    double s = 0;
    for (auto f : m.faces()) {
        std::vector<Eigen::Vector3d> p;
        for (auto v : m.fv_range(f)) p.push_back(to_eigen(m.point(v)));
        s += 0.5 * (p[1] - p[0]).cross(p[2] - p[0]).norm();
    }
    return s;
}

/// Boundary loops as position lists.
std::vector<std::vector<Eigen::Vector3d>> boundary_loops(const TriMesh& m) {
    std::vector<std::vector<Eigen::Vector3d>> loops;
    std::vector<char> used(m.n_halfedges(), 0);
    for (auto h : m.halfedges()) {
        if (!m.is_boundary(h) || used[static_cast<std::size_t>(h.idx())]) continue;
        std::vector<Eigen::Vector3d> loop;
        auto g = h;
        do {
            used[static_cast<std::size_t>(g.idx())] = 1;
            loop.push_back(to_eigen(m.point(m.from_vertex_handle(g))));
            g = m.next_halfedge_handle(g);
        } while (g != h && loop.size() < m.n_halfedges());
        loops.push_back(loop);
    }
    return loops;
}

std::vector<Eigen::Vector3d> equator(const TriMesh& sphere, int n, double z = 0.0) {
    TriangleBvh bvh(sphere);
    std::vector<Eigen::Vector3d> loop;
    for (int i = 0; i < n; ++i) {
        const double t = 2 * std::numbers::pi * i / n + 0.013;
        loop.push_back(bvh.closest_point({std::cos(t), std::sin(t), z})->point);
    }
    return loop;
}

TEST(CutAlongPolyline, IcosphereEquatorGivesTwoMatchingDiscs) {
    const TriMesh sphere = fixtures::icosphere(3, 1.0);
    const auto loop = equator(sphere, 150, 0.1);
    CutOptions opt;
    opt.crown_point = Eigen::Vector3d(0, 0, 1);
    auto cut = cut_along_polyline(sphere, loop, opt);
    ASSERT_TRUE(cut) << cut.error().message;
    const double whole = area(sphere);
    EXPECT_NEAR(area(cut->crown) + area(cut->rest), whole, 1e-9 * whole);
    for (const TriMesh* part : {&cut->crown, &cut->rest}) {
        const long chi = static_cast<long>(part->n_vertices()) - static_cast<long>(part->n_edges()) +
                         static_cast<long>(part->n_faces());
        EXPECT_EQ(chi, 1);  // a disc
        for (auto v : part->vertices()) EXPECT_TRUE(part->is_manifold(v));
    }
    auto lc = boundary_loops(cut->crown), lr = boundary_loops(cut->rest);
    ASSERT_EQ(lc.size(), 1u);
    ASSERT_EQ(lr.size(), 1u);
    ASSERT_EQ(lc[0].size(), lr[0].size());
    EXPECT_EQ(lc[0].size(), cut->cut_loop.size());
    // Same positions, vertex for vertex (the two loops run in opposite directions).
    std::map<std::tuple<double, double, double>, int> seen;
    for (const auto& p : lc[0]) seen[{p.x(), p.y(), p.z()}]++;
    for (const auto& p : lr[0]) EXPECT_EQ(seen.count({p.x(), p.y(), p.z()}), 1u);
    // The crown is the upper part; the cut runs near the loop.
    for (auto v : cut->crown.vertices()) EXPECT_GT(cut->crown.point(v)[2], 0.1 - 0.05);
    EXPECT_GT(cut->inserted_vertices, 0);
}

TEST(CutAlongPolyline, CrownIsThePartAwayFromTheBoundary) {
    // An open cylinder cut near one end: with no hint, neither part is boundary-free; with the loop
    // on a cap-less hemisphere the inside is the part without boundary.
    TriMesh sphere = fixtures::icosphere(3, 1.0);
    // Remove the faces below z = -0.5 to make an open "scan".
    MeshArrays a = to_arrays(sphere);
    MeshArrays open;
    open.positions = a.positions;
    for (auto t : a.triangles)
        if (a.positions[t[0]].z() > -0.5 || a.positions[t[1]].z() > -0.5 || a.positions[t[2]].z() > -0.5)
            open.triangles.push_back(t);
    TriMesh scan = *build_trimesh(open);
    // build_trimesh keeps unused vertices isolated; that is fine for the cut.
    auto cut = cut_along_polyline(scan, equator(scan, 120, 0.3));
    ASSERT_TRUE(cut) << cut.error().message;
    EXPECT_EQ(boundary_loops(cut->crown).size(), 1u);
    EXPECT_EQ(boundary_loops(cut->rest).size(), 2u);
    for (auto v : cut->crown.vertices()) EXPECT_GT(cut->crown.point(v)[2], 0.2);
}

TEST(CutAlongPolyline, OpenLoopIsAnError) {
    const TriMesh sphere = fixtures::icosphere(3, 1.0);
    auto loop = equator(sphere, 150);
    loop.resize(75);  // half the equator
    auto cut = cut_along_polyline(sphere, loop);
    ASSERT_FALSE(cut);
    EXPECT_EQ(cut.error().code, ErrorCode::InvalidInput);
    EXPECT_NE(cut.error().message.find("does not close"), std::string::npos) << cut.error().message;
}

TEST(CutAlongPolyline, BadInputIsAnError) {
    const TriMesh sphere = fixtures::icosphere(2, 1.0);
    EXPECT_EQ(cut_along_polyline(TriMesh{}, equator(sphere, 50)).error().code, ErrorCode::InvalidInput);
    EXPECT_EQ(cut_along_polyline(sphere, {{1, 0, 0}, {0, 1, 0}}).error().code, ErrorCode::InvalidInput);
    std::vector<Eigen::Vector3d> far{{3, 0, 0}, {0, 3, 0}, {-3, 0, 0}, {0, -3, 0}};
    EXPECT_EQ(cut_along_polyline(sphere, far).error().code, ErrorCode::InvalidInput);
}

}  // namespace
}  // namespace crownprep::geo

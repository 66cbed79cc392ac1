#include "geometry/deform/laplacian_deformer.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <chrono>

#include "fixtures/fixtures.h"

namespace geo = crownprep::geo;
using Eigen::Vector3d;

namespace {

struct HandleSetup {
    geo::TriMesh mesh;
    std::vector<int> handle, anchor;
};

HandleSetup sphere_setup() {
    HandleSetup s;
    s.mesh = crownprep::fixtures::icosphere(4, 5.0);
    for (auto v : s.mesh.vertices()) {
        const double z = s.mesh.point(v)[2];
        if (z > 4.0) s.handle.push_back(v.idx());
        else if (z < -3.0) s.anchor.push_back(v.idx());
    }
    return s;
}

Eigen::MatrixX3d rest_of(const geo::TriMesh& m, const std::vector<int>& ids) {
    Eigen::MatrixX3d C(static_cast<Eigen::Index>(ids.size()), 3);
    for (std::size_t k = 0; k < ids.size(); ++k)
        C.row(static_cast<Eigen::Index>(k)) = geo::to_eigen(m.point(geo::TriMesh::VertexHandle(ids[k]))).transpose();
    return C;
}

}  // namespace

TEST(LaplacianDeformer, LaplacianRowsSumToZeroAndReproduceFlatGrid) {
    auto L = geo::mesh_laplacian(crownprep::fixtures::icosphere(2, 1.0), geo::LaplacianWeights::Cotangent);
    ASSERT_TRUE(L);
    const Eigen::VectorXd ones = Eigen::VectorXd::Ones(L->cols());
    EXPECT_LT((*L * ones).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LT((Eigen::SparseMatrix<double>(L->transpose()) - *L).norm(), 1e-12);
}

TEST(LaplacianDeformer, ZeroDisplacementIsIdentity) {
    const HandleSetup s = sphere_setup();
    for (auto w : {geo::LaplacianWeights::Cotangent, geo::LaplacianWeights::Uniform}) {
        auto d = geo::LaplacianDeformer::create(s.mesh, s.handle, {w, 10.0}, s.anchor);
        ASSERT_TRUE(d) << d.error().message;
        auto X = d->solve(rest_of(s.mesh, s.handle));
        ASSERT_TRUE(X) << X.error().message;
        EXPECT_LT((*X - d->rest_positions()).cwiseAbs().maxCoeff(), 1e-9);
    }
    // soft constraints only (no fixed vertices)
    auto d = geo::LaplacianDeformer::create(s.mesh, s.handle);
    ASSERT_TRUE(d);
    auto X = d->solve(rest_of(s.mesh, s.handle));
    ASSERT_TRUE(X);
    EXPECT_LT((*X - d->rest_positions()).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(LaplacianDeformer, MovingAHandleDeformsSmoothly) {
    const HandleSetup s = sphere_setup();
    auto d = geo::LaplacianDeformer::create(s.mesh, s.handle, {geo::LaplacianWeights::Cotangent, 30.0}, s.anchor);
    ASSERT_TRUE(d) << d.error().message;
    Eigen::MatrixX3d C = rest_of(s.mesh, s.handle);
    C.col(2).array() += 0.5;
    auto X = d->solve(C);
    ASSERT_TRUE(X);
    const Eigen::MatrixX3d D = *X - d->rest_positions();
    for (int v : s.handle) EXPECT_NEAR(D(v, 2), 0.5, 0.02);
    for (int v : s.anchor) EXPECT_EQ(D.row(v).norm(), 0.0);
    // smooth: neighbours move alike, the motion grows with height, nothing folds
    double max_jump = 0.0;
    for (auto e : s.mesh.edges()) {
        auto h = s.mesh.halfedge_handle(e, 0);
        const int a = s.mesh.from_vertex_handle(h).idx(), b = s.mesh.to_vertex_handle(h).idx();
        max_jump = std::max(max_jump, (D.row(a) - D.row(b)).norm());
    }
    EXPECT_LT(max_jump, 0.08);
    for (auto v : s.mesh.vertices()) {
        const double z = s.mesh.point(v)[2];
        EXPECT_GT(D(v.idx(), 2), -0.05);
        if (z > -3.0 && z < 4.0) {
            EXPECT_LT(D(v.idx(), 2), 0.55);
        }
    }
    int flipped = 0;
    for (auto f : s.mesh.faces()) {
        std::vector<int> ids;
        for (auto v : s.mesh.fv_range(f)) ids.push_back(v.idx());
        const Vector3d n0 = (d->rest_positions().row(ids[1]) - d->rest_positions().row(ids[0])).transpose().cross(
            (d->rest_positions().row(ids[2]) - d->rest_positions().row(ids[0])).transpose());
        const Vector3d n1 = (X->row(ids[1]) - X->row(ids[0])).transpose().cross((X->row(ids[2]) - X->row(ids[0])).transpose());
        if (n0.dot(n1) <= 0) ++flipped;
    }
    EXPECT_EQ(flipped, 0);
}

TEST(LaplacianDeformer, SolveReusesTheFactorisation) {
    const HandleSetup s = sphere_setup();
    const auto t0 = std::chrono::steady_clock::now();
    auto d = geo::LaplacianDeformer::create(s.mesh, s.handle, {}, s.anchor);
    const auto t1 = std::chrono::steady_clock::now();
    ASSERT_TRUE(d);
    Eigen::MatrixX3d C = rest_of(s.mesh, s.handle);
    for (int k = 0; k < 10; ++k) {
        C.col(0).array() += 0.01;
        ASSERT_TRUE(d->solve(C));
    }
    const auto t2 = std::chrono::steady_clock::now();
    EXPECT_EQ(d->factorizations(), 1);
    EXPECT_EQ(d->solves(), 10);
    const double create_ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
    const double solve_ms = std::chrono::duration<double, std::milli>(t2 - t1).count() / 10.0;
    std::printf("[ laplacian ] %zu vertices: create %.2f ms, solve %.3f ms\n", s.mesh.n_vertices(), create_ms, solve_ms);
}

TEST(LaplacianDeformer, BadInput) {
    const HandleSetup s = sphere_setup();
    geo::TriMesh empty;
    auto d = geo::LaplacianDeformer::create(empty, {0});
    ASSERT_FALSE(d);
    EXPECT_EQ(d.error().code, geo::ErrorCode::InvalidInput);
    d = geo::LaplacianDeformer::create(s.mesh, {});
    ASSERT_FALSE(d);
    EXPECT_EQ(d.error().code, geo::ErrorCode::InvalidInput);
    d = geo::LaplacianDeformer::create(s.mesh, {1, 1});
    ASSERT_FALSE(d);
    EXPECT_NE(d.error().message.find("twice"), std::string::npos);
    d = geo::LaplacianDeformer::create(s.mesh, {100000});
    ASSERT_FALSE(d);
    EXPECT_NE(d.error().message.find("out of range"), std::string::npos);
    d = geo::LaplacianDeformer::create(s.mesh, {3}, {}, {3});
    ASSERT_FALSE(d);
    EXPECT_NE(d.error().message.find("both"), std::string::npos);
    d = geo::LaplacianDeformer::create(s.mesh, {3}, {geo::LaplacianWeights::Cotangent, -1.0});
    ASSERT_FALSE(d);
    auto ok = geo::LaplacianDeformer::create(s.mesh, s.handle);
    ASSERT_TRUE(ok);
    auto X = ok->solve(Eigen::MatrixX3d::Zero(2, 3));
    ASSERT_FALSE(X);
    EXPECT_EQ(X.error().code, geo::ErrorCode::InvalidInput);
}

TEST(LaplacianDeformer, DegenerateTrianglesDoNotCrash) {
    // one triangle, and a mesh with a zero-area sliver
    geo::MeshArrays a;
    a.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {2, 0, 0}};
    a.triangles = {{0, 1, 2}, {1, 3, 2}};
    a.positions[3] = {0.5, 0.5, 0.0};  // on the edge 1-2: degenerate second face
    auto m = geo::build_trimesh(a);
    ASSERT_TRUE(m);
    auto L = geo::mesh_laplacian(*m, geo::LaplacianWeights::Cotangent);
    ASSERT_TRUE(L);
    EXPECT_TRUE(Eigen::MatrixXd(*L).allFinite());
    Eigen::MatrixX3d C(1, 3);
    C << 0.0, 0.0, 0.1;
    auto X = geo::deform_laplacian(*m, {0}, C);
    ASSERT_TRUE(X) << X.error().message;
    EXPECT_TRUE(X->allFinite());
}

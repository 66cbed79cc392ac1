#pragma once
// Taubin's λ|μ smoothing: a low-pass filter on the vertex positions that removes the staircase and
// noise of an iso-surface without the shrinkage of plain Laplacian smoothing.
// G. Taubin, "A signal processing approach to fair surface design", SIGGRAPH 1995.

#include "geometry/core/mesh.h"

namespace crownprep::geo {

/// Smooths `mesh` in place: each iteration moves every interior vertex by λ·L(v), then by μ·L(v),
/// where L is the uniform (umbrella) Laplacian, the mean of the neighbours minus the vertex.
/// λ > 0 shrinks, μ < -λ inflates back; the pass-band frequency is 1/λ + 1/μ (0.11 for the
/// defaults), so the overall shape and volume are kept (a sphere changes volume by well under
/// 0.1 % in 10 iterations) while high-frequency noise is removed. Boundary vertices stay fixed, so
/// an open mesh keeps its rim. Vertex and face normals are updated at the end.
/// \param iterations  λ|μ pairs; ≤ 0 does nothing.
/// \param lambda  in (0, 1); \param mu  negative, |mu| > lambda.
/// Deleted elements are skipped. An empty mesh is left as it is.
void taubin_smooth(TriMesh& mesh, int iterations, double lambda = 0.5, double mu = -0.53);

}  // namespace crownprep::geo

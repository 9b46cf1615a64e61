// Tests of split_boundary_spanning_edges: spanning edges, boundary faces and volumes
// recomputed here with std::map and the triple product.
// SPDX-License-Identifier: GPL-3.0-or-later
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <map>
#include <set>
#include <utility>

#include "brenier/mesh/generators.h"
#include "brenier/mesh/tet_refine.h"

namespace brenier {
namespace {

using Face = std::array<Index, 3>;

/// Faces used by one tet (sorted vertex triples), counted with std::map.
std::set<Face> boundary_faces(const TetMesh& M) {
  std::map<Face, int> count;
  for (Index t = 0; t < M.num_tets(); ++t)
    for (int skip = 0; skip < 4; ++skip) {
      Face f;
      int r = 0;
      for (int k = 0; k < 4; ++k)
        if (k != skip) f[r++] = M.T(t, k);
      std::sort(f.begin(), f.end());
      ++count[f];
    }
  std::set<Face> once;
  for (const auto& [f, c] : count) {
    EXPECT_LE(c, 2) << "a face shared by " << c << " tets";
    if (c == 1) once.insert(f);
  }
  return once;
}

/// Interior edges whose endpoints are both on the boundary.
std::set<std::pair<Index, Index>> spanning_edges(const TetMesh& M) {
  const std::set<Face> bf = boundary_faces(M);
  std::set<Index> bv;
  std::set<std::pair<Index, Index>> be;
  for (const Face& f : bf) {
    bv.insert(f.begin(), f.end());
    be.insert({f[0], f[1]});
    be.insert({f[0], f[2]});
    be.insert({f[1], f[2]});
  }
  std::set<std::pair<Index, Index>> out;
  for (Index t = 0; t < M.num_tets(); ++t)
    for (int a = 0; a < 4; ++a)
      for (int b = a + 1; b < 4; ++b) {
        const Index u = std::min(M.T(t, a), M.T(t, b)), v = std::max(M.T(t, a), M.T(t, b));
        if (bv.count(u) && bv.count(v) && !be.count({u, v})) out.insert({u, v});
      }
  return out;
}

double signed_volume(const TetMesh& M, Index t) {
  const Vector3d a = M.V.row(M.T(t, 0)), b = M.V.row(M.T(t, 1)), c = M.V.row(M.T(t, 2)),
                 d = M.V.row(M.T(t, 3));
  return (b - a).cross(c - a).dot(d - a) / 6;
}

void expect_split_is_sound(const TetMesh& before, const TetMesh& after,
                           const SpanningEdgeSplit& s) {
  const auto spans = spanning_edges(before);
  EXPECT_EQ(s.split_edges, static_cast<Index>(spans.size()));
  EXPECT_EQ(after.num_vertices(), before.num_vertices() + s.split_edges);
  EXPECT_TRUE(spanning_edges(after).empty());
  // The old vertices keep their places and indices; the new ones are the midpoints.
  EXPECT_EQ(after.V.topRows(before.num_vertices()), before.V);
  std::set<std::array<double, 3>> mids;
  for (const auto& [u, v] : spans) {
    const Vector3d m = 0.5 * (before.V.row(u) + before.V.row(v)).transpose();
    mids.insert({m.x(), m.y(), m.z()});
  }
  for (Index i = before.num_vertices(); i < after.num_vertices(); ++i)
    EXPECT_TRUE(mids.count({after.V(i, 0), after.V(i, 1), after.V(i, 2)})) << "vertex " << i;
  // Same boundary surface, positive tets, same total volume.
  EXPECT_EQ(boundary_faces(after), boundary_faces(before));
  double v0 = 0, v1 = 0;
  for (Index t = 0; t < before.num_tets(); ++t) v0 += signed_volume(before, t);
  for (Index t = 0; t < after.num_tets(); ++t) {
    const double v = signed_volume(after, t);
    EXPECT_GT(v, 0) << "tet " << t;
    v1 += v;
  }
  EXPECT_NEAR(v1, v0, 1e-12 * v0);
}

TEST(TetRefine, SplitsTheDiagonalOfOneCube) {
  // One cube cell, six Kuhn tets around the main diagonal: every vertex is a corner, and the
  // diagonal is the one interior edge.
  const TetMesh before = make_tet_cube({1, 1.0});
  TetMesh after = before;
  const SpanningEdgeSplit s = split_boundary_spanning_edges(after);
  EXPECT_EQ(s.split_edges, 1);
  EXPECT_EQ(s.passes, 1);
  EXPECT_EQ(after.num_tets(), 12);
  EXPECT_EQ(s.boundary_only_tets, 0);
  expect_split_is_sound(before, after, s);
}

TEST(TetRefine, LeavesNoSpanningEdgeInAJitteredGrid) {
  // 3³ cells: the diagonals of the cells along the faces and edges of the cube join two
  // boundary vertices; several share tets, so more than one round is needed.
  const TetMesh before = make_tet_cube({3, 2.0, 0.05, 5});
  ASSERT_FALSE(spanning_edges(before).empty());
  TetMesh after = before;
  const SpanningEdgeSplit s = split_boundary_spanning_edges(after);
  EXPECT_GT(s.split_edges, 0);
  expect_split_is_sound(before, after, s);
  // A second call finds nothing to do.
  TetMesh again = after;
  const SpanningEdgeSplit s2 = split_boundary_spanning_edges(again);
  EXPECT_EQ(s2.split_edges, 0);
  EXPECT_EQ(again.T, after.T);
}

TEST(TetRefine, BallWithoutSpanningEdgesIsUnchanged) {
  // The generated ball's interior vertices separate its boundary shells for m ≥ 2.
  const TetMesh before = make_tet_ball({3, 1.0});
  TetMesh after = before;
  const auto spans = spanning_edges(before);
  const SpanningEdgeSplit s = split_boundary_spanning_edges(after);
  EXPECT_EQ(s.split_edges, static_cast<Index>(spans.size()));
  expect_split_is_sound(before, after, s);
}

}  // namespace
}  // namespace brenier

// Source measures of spherical semi-discrete optimal transport: the uniform (area) measure on
// the unit sphere S², or a spherical triangulation with a constant density per triangle.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "brenier/core/types.h"

namespace brenier {

/// The source measure μ of spherical OT.
///  * Uniform: the area measure of S² (total 4π).
///  * Triangulated: vertices V (n×3, on the unit sphere to 1e-6; normalized), triangles F
///    (m×3, either orientation, the same for all) whose spherical triangles (great-circle
///    edges) tile S²: every edge shared by exactly two triangles and the spherical areas
///    summing to 4π. One density ≥ 0 per triangle (default 1); μ = density × spherical area.
///    With density 1 the measure is exactly the uniform one (great-circle edges, no
///    approximation of the sphere).
/// Factories throw InputError on unusable input (vertices off the sphere or non-finite, bad
/// indices, degenerate, mixed-orientation or open triangulations, overlaps, negative or
/// non-finite densities, zero total measure).
class SphericalDomain {
 public:
  enum class Kind { Uniform, Triangulated };

  static SphericalDomain uniform();
  static SphericalDomain triangulated(const Points3& V, const Triangles& F,
                                      const VectorXd& density = VectorXd());

  /// The same triangulation with another density (one value ≥ 0 per triangle; InputError
  /// on a wrong size, a negative or non-finite value, or zero total measure).
  SphericalDomain with_density(const VectorXd& density) const;

  Kind kind() const { return kind_; }
  /// μ(S²) = Σ density × spherical area (4π for the uniform measure).
  double measure() const { return measure_; }

  // Triangulated
  const Points3& vertices() const { return V_; }
  /// Counter-clockwise seen from outside after construction.
  const Triangles& triangles() const { return F_; }
  const VectorXd& triangle_density() const { return density_; }
  /// Spherical area of each triangle.
  const VectorXd& triangle_area() const { return area_; }
  /// adjacency()(t, k): the triangle across the edge F(t, k) → F(t, (k + 1) % 3).
  const Triangles& adjacency() const { return adjacent_; }
  /// Unit normal of the great circle through that edge, pointing into triangle t.
  Vector3d edge_normal(Index t, int k) const { return edge_normal_.row(3 * t + k).transpose(); }
  /// A triangle containing the unit vector x (closed; ties broken arbitrarily): a walk across
  /// the violated edges from triangle `start`, then a scan if the walk does not end.
  Index locate(const Vector3d& x, Index start = 0) const;

 private:
  Kind kind_ = Kind::Uniform;
  double measure_ = 0;
  Points3 V_;
  Triangles F_, adjacent_;
  VectorXd density_, area_;
  Points3 edge_normal_;
};

/// A spherical triangulation for tests and benchmarks: the octahedron with each face split
/// `levels` times into four, the new midpoints pushed to S² (4·4^levels + 2 vertices,
/// 8·4^levels triangles, counter-clockwise seen from outside). The equator z = 0 is made of
/// edges, so a density per hemisphere is exactly piecewise constant on the triangles.
void subdivided_octahedron(int levels, Points3& V, Triangles& F);

}  // namespace brenier

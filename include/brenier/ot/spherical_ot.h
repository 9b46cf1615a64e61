// Semi-discrete optimal transport on the unit sphere S² with the chordal quadratic cost
// |x − y|² (= 2 − 2⟨x, y⟩ on S²), from the uniform (area) measure or a per-triangle density
// on a spherical triangulation (spherical_domain.h): spherical Laguerre cells and damped
// Newton on their weights.
//
// Construction: the cells are the 3D power cells of the weighted targets restricted to S²
// (cellᵢ = {x ∈ S² : |x − yᵢ|² − wᵢ ≤ |x − yⱼ|² − wⱼ}), i.e. intersections of S² with
// half-spaces ⟨x, yⱼ − yᵢ⟩ ≤ (wᵢ − wⱼ)/2, bounded by small-circle arcs. Their combinatorics come
// from CGAL's 3D regular triangulation (exact predicates) of the targets plus one auxiliary
// point at the origin, whose weight keeps its cell inside the ball: it removes the
// all-points-cospherical degeneracy of w = 0 (the triangulation becomes the cone over the
// spherical regular triangulation). Why this route rather than the stereographic one: the
// cost and the measure stay those of the sphere itself (no unbounded planar domain, no
// density 4/(1+|z|²)² to integrate, no pole singled out), and the cells are exact.
// Integrals are closed forms on small-circle arcs: the area as a fan of spherical triangles
// over the chords (Van Oosterom–Strackee) plus the arc segments, on the branch that
// Gauss–Bonnet fixes (error proportional to the cell's area, so Σ areas = 4π to ~1e-14);
// ∫x dA by the vector-area formula ½∮ x × dx; facet arc lengths for the Hessian
// ∂μᵢ/∂wⱼ = −Δφᵢⱼ / (2|yᵢ − yⱼ|) (Δφ the arc's angle about its circle's centre). With a
// triangulated source each cell is further cut by the great-circle edges of the triangles it
// meets (found breadth-first across the mesh) and every piece weighted by its triangle's
// density, the Hessian entries too: ∂μᵢ/∂wⱼ = −Σ_t ρ_t Δφᵢⱼ,t / (2|yᵢ − yⱼ|).
// Cells are assumed simply connected (true unless weights differ by far more than the
// squared spacing of the targets).
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <string>
#include <vector>

#include "brenier/core/error.h"
#include "brenier/core/types.h"
#include "brenier/ot/power_diagram.h"
#include "brenier/ot/semi_discrete_ot.h"
#include "brenier/ot/spherical_domain.h"

namespace brenier {

struct SphericalPowerCells {
  PowerDiagram2 diagram;  ///< combinatorics (compressed rows of neighbours; name shared with 2D)
  VectorXd mass;          ///< μ of each cell (its area for the uniform measure)
  Points3 centroid;       ///< ∫ x dμ / μ(cell) (inside the ball; normalize for a point on S²)
  VectorXd cost;          ///< ∫ |x − yᵢ|² dμ
  std::vector<double> facet;     ///< ∫ ρ ds over the common boundary (arc length for the
                                 ///< uniform measure), per neighbour slot
  std::vector<double> coupling;  ///< −∂μᵢ/∂wⱼ per neighbour slot
  Index empty_cells = 0;
  double diagram_seconds = 0, integration_seconds = 0;
};

/// Targets y: n×3 on the unit sphere (|yᵢ| = 1 to 1e-9; InputError otherwise), weights n.
SphericalPowerCells compute_spherical_power_cells(const SphericalDomain& domain, const Points3& y,
                                                  const VectorXd& weights);
/// The uniform measure.
SphericalPowerCells compute_spherical_power_cells(const Points3& y, const VectorXd& weights);

struct SphericalOtResult : OtResult3 {
  /// Stages of the density continuation before the wanted density (0 = direct Newton);
  /// `iterations`, `history` (a stage's errors against that stage's masses), diagrams,
  /// factorizations and CG iterations include theirs.
  int continuation_stages = 0;
  double analyze_seconds = 0, factorize_seconds = 0;  ///< parts of linear_seconds (CHOLMOD)
};

/// The source measure μ of `domain` to Σ νᵢ δ_{yᵢ}; masses scaled to total μ(S²) (4π for the
/// uniform measure). Start w = 0 (spherical Voronoi: no empty cell for distinct targets and
/// the uniform measure; a start cell over zero-density triangles only is refused as invalid
/// input); coincident targets are refused; targets are normalized to |y| = 1 after the
/// check (|y| = 1 to 1e-6 required). Gauge: w₀ keeps its start value. Newton as in the
/// planar solver (damped_newton: KMT step rule, CHOLMOD then preconditioned CG); a trial
/// step is rejected without integrating the rest of its cells as soon as one is found empty
/// (a target hidden in the 3D triangulation, or, the usual case, a cell that misses the
/// sphere, which only its clipping reveals). Options as
/// in the planar solver (coincident and keep_polygons are ignored).
/// Density continuation (triangulated source whose densities differ by 2× or more, no
/// initial_weights): a sharp density (a jump, a steep ramp) lets the full Newton step hide
/// many cells and the damped steps stay short for many iterations (a 4:1 jump between the
/// hemispheres, 2000 targets on 8192 triangles: 22 iterations, 85 diagrams from w = 0). The
/// solve goes through the density smoothed over geodesic widths ε = 0.3, 0.1, 0.03, … (each
/// ≥ half the mean spacing of the triangles' centroids and ≥ ¼ of the targets' spacing; lazy
/// random-walk averaging over edge-adjacent triangles, 4(ε/d̄)² steps for centroid spacing
/// d̄), each stage warm-started and solved to max(tolerance, 0.3), then the wanted density
/// to the tolerance (same example: 11 iterations, 21 diagrams, to 5.7e-9).
SphericalOtResult solve_spherical_ot(const SphericalDomain& domain, const Points3& targets,
                                     const VectorXd& masses,
                                     const SemiDiscreteOtOptions& options = {});
/// The uniform measure on S².
SphericalOtResult solve_spherical_ot(const Points3& targets, const VectorXd& masses,
                                     const SemiDiscreteOtOptions& options = {});

}  // namespace brenier

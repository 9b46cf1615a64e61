// Semi-discrete optimal transport in 3D: the uniform measure on the unit ball B³ to weighted
// targets, by damped Newton on the power weights (the same loop as the planar and spherical
// solvers, ot/damped_newton.h).
//
// Cells: cellᵢ = {x ∈ B³ : |x − yᵢ|² − wᵢ ≤ |x − yⱼ|² − wⱼ ∀j} (power-distance convention,
// power_diagram.h). Combinatorics from CGAL's 3D regular triangulation (exact predicates);
// each cell is the convex polyhedron cut from a box around the ball by its neighbours'
// half-spaces, intersected with the ball exactly: the volume, first and second moments of
// P ∩ B³ are sums over the faces F of P (plane at signed distance d_F from the origin) of
//   d_F·(moment of F ∩ disk) over the flat part and sgn(d_F)·(moment of the solid angle that
//   F \ disk subtends) over the spherical part
// (rays from the origin cross each face once, B³ is star-shaped from the origin), so no
// sphere is ever discretized. Precisely, for a face F with outward unit normal n on the plane
// n·x = d, the disk D = plane ∩ B³ (centre d·n, radius √(1 − d²), empty for |d| ≥ 1) and
// Ω, M the signed solid angle and vector moment ∫ω dω of a planar region seen from the origin:
//   |P ∩ B³|        = Σ_F [ d·area(F ∩ D)       + Ω(F \ D) ] / 3
//   ∫_{P∩B³} x dV   = Σ_F [ d·∫_{F∩D} x dA      + M(F \ D) ] / 4
//   ∫_{P∩B³} |x|² dV = Σ_F [ d·∫_{F∩D} |x|² dA  + Ω(F \ D) ] / 5
// (divergence theorem on P ∩ B³ with the fields x, x_k·x, |x|²·x; the spherical part
// ∂B³ ∩ P is traded for the flux of x/|x|³ and x_k·x/|x|⁴, divergence-free, through F \ D).
// F ∩ D is a convex region bounded by segments and circular arcs, integrated in closed form;
// Ω(F \ D) = Ω(F) − Ω(F ∩ D) by Van Oosterom–Strackee triangles fanned from the foot d·n and
// exact cone sectors (1 − |d|)·Δθ for the arcs; M by ½∮ ω × dω (great-circle arcs for the
// segments, the small circle itself for the arcs). Faces inside the ball skip the solid
// angles (they cancel exactly). Hessian: ∂μᵢ/∂wⱼ = −area(Fᵢⱼ ∩ B³) / (2|yᵢ − yⱼ|), the facet
// area being the mean of the two cells' measurements of their common face.
// Paper: Lévy, "A numerical algorithm for L2 semi-discrete optimal transport in 3D", M2AN 2015
// (the same problem; there the cells are clipped against a tetrahedral mesh, here against the
// exact ball); Newton step rule of Kitagawa–Mérigot–Thibert (semi_discrete_ot.h).
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <string>
#include <vector>

#include "brenier/core/error.h"
#include "brenier/core/types.h"
#include "brenier/ot/power_diagram.h"
#include "brenier/ot/semi_discrete_ot.h"

namespace brenier {

/// Combinatorics of a 3D power diagram, in the same compressed-row form as the planar one
/// (PowerDiagram2's fields are dimension-free: num_sites, hidden, offsets, neighbors).
using PowerDiagram3 = PowerDiagram2;

/// Builds the 3D regular triangulation of the weighted sites (n×3, weights n; CGAL, exact
/// predicates, spatially sorted insertion, hidden points not stored): hidden sites and, per
/// visible site, its neighbours sorted by index (the finite edges). Exactly coincident sites
/// keep one vertex; the others are hidden. `seconds` is the construction time (the
/// benchmark's unit). sites_spatially_sorted: the sites are already in a spatial order (e.g.
/// along a Hilbert curve) and are inserted in index order, each located from the previous
/// one, without CGAL's own spatial sort. Throws InputError when the sizes differ.
PowerDiagram3 build_power_diagram_3(const Points3& sites, const VectorXd& weights,
                                    bool sites_spatially_sorted = false);

struct BallPowerCells {
  PowerDiagram3 diagram;
  VectorXd mass;                 ///< |cellᵢ ∩ B³|
  Points3 centroid;              ///< ∫ x dV / mass (NaN for an empty cell)
  VectorXd cost;                 ///< ∫ |x − yᵢ|² dV
  std::vector<double> facet;     ///< area of the common face ∩ B³, per neighbour slot
  std::vector<double> coupling;  ///< −∂μᵢ/∂wⱼ = facet / (2|yᵢ − yⱼ|), per neighbour slot
  Index empty_cells = 0;
  double diagram_seconds = 0, integration_seconds = 0;
};

/// Cells of sites y (n×3, anywhere in space) with weights w, integrated against the
/// Lebesgue measure on B³ (total 4π/3; Σ mass = 4π/3 to rounding). TBB-parallel over cells.
/// A cell that does not meet the ball (or a hidden site) has mass 0 and counts in
/// empty_cells. Accuracy: the moments are exact up to rounding of the O(1) solid angles the
/// faces outside the ball subtend, i.e. ~1e-16 absolute (a cell of volume 1e-6 has its
/// volume to ~1e-10 relative or better, one below ~1e-16 may come out empty). Throws InputError for mismatched sizes or non-finite coordinates/weights.
BallPowerCells compute_ball_power_cells(const Points3& y, const VectorXd& weights);

/// One run of damped Newton inside solve_ball_ot: the direct run (factor 0) or a stage of
/// the mass continuation, with what it asked for and what it cost.
struct BallOtStage {
  double factor = 0;  ///< most a cell's wanted mass may change by (0: the direct run)
  double spread = 0;  ///< max_i |log(νᵢ / μᵢ)| at the stage's start (μ: the cells reached)
  double alpha = 1;   ///< ν_s ∝ μ^(1−α) ν^α; 1 for the direct run and the last stage
  int iterations = 0, halvings = 0, diagrams = 0;
  double max_relative_error = 0;  ///< against ν (the wanted masses) at the stage's end
  double seconds = 0;
  std::string status;  ///< "ok" or the Newton loop's failure
};

/// start: "voronoi", "scaled voronoi (s = …)" or "given" (+ " + mass continuation").
struct BallOtResult : OtResult3 {
  /// Parts of linear_seconds spent in CHOLMOD (the rest: assembly, AMG setups, CG).
  double analyze_seconds = 0, factorize_seconds = 0;
  int continuation_stages = 0;  ///< stages of the mass continuation (0 = direct Newton)
  /// Low-order parts of the weights (weights + weights_low is the solution, |weights_low| ≤
  /// ½ ulp); the cells reported are those of the compensated weights, which differ from
  /// those of `weights` alone only for targets closer than ~1e-6. Empty when no Newton ran.
  VectorXd weights_low;
  std::vector<BallOtStage> stages;  ///< the direct run, then every continuation stage
};

/// Uniform measure on B³ to Σ νᵢ δ_{yᵢ}; masses scaled to total 4π/3 (the scale reported).
/// Start: w = 0 when every Voronoi cell meets the ball with positive volume, else the safe
/// start of the planar solver (w = (1 − s)|yᵢ|², the Voronoi diagram of the points s·yᵢ
/// pulled into the ball of radius 0.9), so targets on the sphere or outside the ball are
/// solved. Coincident targets are refused (status failure, invalid_input, naming the pair)
/// whatever options.coincident says; non-finite coordinates, non-positive masses and wrong
/// sizes likewise. Options as in the planar
/// solver (coincident and keep_polygons are ignored). Linear algebra (options.linear_solver):
/// Automatic takes CHOLMOD below 8 000 targets and AMG-preconditioned CG above (the 3D
/// Cholesky factor fills in: at 10⁵ targets one factorization took ~40 % of the solve);
/// either way one preconditioner (factor or hierarchy) is kept from
/// iteration to iteration and across the continuation stages while CG converges on it.
/// Internally the targets are renumbered along a Hilbert curve (memory locality; every
/// diagram is built in that order without a new spatial sort); results come back in input
/// order.
///
/// Crowded targets (e.g. the harmonic image of a solid, where a protrusion's vertices are
/// squeezed into a tiny region yet must receive its large volume): when the direct Newton
/// finds no admissible step within 12 halvings, the solve goes on by mass continuation from
/// the cells it reached (masses μ): stages ν_s ∝ μ^(1−α) ν^α, α chosen so that no cell's
/// wanted mass changes by more than a factor f (f = 4 at first, squared up to 1e8 after a
/// stage whose Newton steps were all taken in full, square-rooted after one that failed), each
/// solved by the same damped Newton warm-started from the previous weights to 25 % (the last,
/// ν itself, to options.tolerance), each with at most 10 step halvings. `stages` records the
/// direct run and every stage (factor, spread, iterations, halvings, diagrams, seconds). Every accepted iterate has non-empty cells, so the cells never
/// collapse; `continuation_stages` counts the stages, `start` ends in " + mass continuation",
/// `iterations` and `history` include all stages (errors in a stage's history entries are
/// against that stage's masses). Options.max_step_halvings ≤ 12 disables the continuation.
/// Other failures (status false, best iterate returned): a singular Newton system, no
/// admissible step (direct, or the continuation's factor below 1.01), the iteration limit
/// (options.max_iterations counts all stages; at most 200 stages).
BallOtResult solve_ball_ot(const Points3& targets, const VectorXd& masses,
                           const SemiDiscreteOtOptions& options = {});

}  // namespace brenier

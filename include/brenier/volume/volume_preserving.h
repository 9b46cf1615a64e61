// Volume-preserving and importance-driven (measure-controlled) maps of a topological ball
// onto the unit ball B³: a volumetric harmonic map composed with a semi-discrete optimal
// transport map (the volumetric half of the OMT parameterizations of Gu et al., "Area-
// preserving surface mapping using optimal mass transport" and Su et al., "Volume preserving
// mesh parameterization based on optimal mass transportation", CAD 2017; DESIGN.md §1.1, §3).
//
// Pipeline, for a tet mesh whose boundary is a closed genus-0 surface:
//  1. harmonic map F: M → B³ (volume/volumetric_map.h) with the spherical conformal map of
//     the boundary (volume/boundary_map.h) as Dirichlet data;
//  2. target measure Σ νᵢ δ_{F(vᵢ)}, νᵢ = Σ_{t ∋ i} q_t / 4 · |B³| where q_t is tet t's share
//     of the input volume (times its importance weight, renormalized; volume_importance.h);
//  3. semi-discrete OT from the uniform measure on B³ to those targets (ot/ball_ot.h, exact
//     ball clipping, damped Newton); every vertex moves to the centroid of its power cell.
//     Boundary vertices are then projected radially onto S² (`boundary_on_sphere`, default):
//     the cell of a boundary vertex is a slab along the sphere and its centroid lies about half
//     the slab's depth inside, so without the projection the outer layer of the ball is lost
//     to the boundary tets (their image volume falls short of their cells' volume) and the
//     boundary stops being a sphere;
//  4. mass correction (`mass_corrections`): the OT is solved again from the previous weights
//     with νᵢ multiplied by (wanted / achieved vertex volume of the image), which removes part
//     of the smoothing bias of the centroid step; the iterate with the lowest logV is kept. A
//     correction solve may take as many Newton iterations as the first solve took (at least
//     10) and no mass continuation (at most 12 step halvings), else it stops (a warning says
//     so) and the corrections end there;
//  5. repair of inverted tets (signed image volume ≤ 0). First the whole-mesh stage
//     (`global_untangle`): the foldover-free energy of Garanzha et al. 2021 over every vertex
//     (boundary sliding on S², its faces kept unfolded by order elements; a region run that
//     leaves faces folded is redone with a stronger order barrier), references the input tets
//     scaled to their wanted volumes, θ = 0.99 toward volume, then the same energy on rings
//     around what is still folded; it lowers logV as well (hand: 0.52 → 0.15 before the
//     polish). When the whole-mesh run leaves more than 0.1 % of the tets defective, it is
//     made from the harmonic image too, and the rest of the repair goes on from whichever
//     leaves fewer defects (`global_untangle_harmonic_start`, `repair_start`). What it leaves
//     goes to passes:
//     a. kernel moves: rounds over the vertices of inverted tets (after `untangle_rounds`
//        rounds grown by one ring of neighbours, up to `untangle_max_rings`), each vertex
//        moved with its neighbours fixed: a star with inverted tets to the maximizer of the
//        concave untangling objective −Σ_t max(0, β − h_t) (h_t the height of the vertex above
//        the plane of the face opposite it, β = 1 % of the star's size; Freitag–Plassmann
//        style), kept only if fewer of its tets stay inverted (or as many with a better
//        objective); a star with all tets positive towards the Chebyshev centre of its kernel
//        (max of min h_t), stopping where min h_t reaches half the centre's, so that the OT
//        positions are kept where possible. Both maximizations use the ellipsoid method;
//        interior vertices stay inside B³ (the sphere is one more constraint), boundary
//        vertices move on S² in a tangent chart;
//     b. tets with all four vertices on S² (no interior move changes them: with its vertices
//        on S² such a tet is positive iff its fourth vertex lies outside the spherical
//        circumcircle of the other three, a Delaunay-like condition on the boundary): kernel
//        moves of the boundary vertices on S² against the constraints among boundary vertices
//        only (those tets, and each boundary face's cone to the origin, which keeps the faces
//        oriented on the sphere), the interior tets left to c;
//     c. the vertices within 2, then 4 rings of the inverted tets untangled by the
//        foldover-free method of Garanzha et al. 2021 (untangle/untangle.h) with every other
//        vertex fixed; the boundary vertices of that region slide on S² (SlidingConstraints,
//        `untangle_slide_boundary`; else they are fixed, and a tet whose boundary face is
//        folded on the sphere cannot be repaired here). Reference of a tet that is positive
//        in the image (volume above 1e-3 of its wanted one): itself (`untangle_current_
//        reference`), so that only the folded region deforms; of the others, its input shape
//        (`untangle_input_shape`; else its harmonic image) scaled to its wanted volume. (With
//        the input shape for every tet the pass reduced nothing on hand or man: it pulled
//        the whole region towards the input's shapes.) A run is kept only if fewer tets
//        stay inverted (20 ε-updates of 100 L-BFGS steps at most; not run again when it
//        helped nothing);
//     d. kernel moves again; b–d are repeated (6 rounds at most) while a round lowers the
//        number of inverted tets;
//     e. boundary faces still folded over on S²: pass b for every boundary vertex, then
//        kernel moves, kept only if fewer defects remain;
//     f. what is still left (`image_untangle`): the untangler of c on 2, 3, 4 rings with the
//        current image as every tet's reference, then kernel moves and e, kept together only
//        if fewer defects remain, in rounds while one helps.
//     The boundary stays on S² throughout (b and c move it on S², exactly: c's sliding
//     vertices are projected radially at the end). What cannot be
//     repaired is counted in `inverted_tets` (`inverted_boundary_tets`: of them, those with
//     all four vertices on S²) and in `warnings`, never hidden;
//  6. local volume polish (`polish_sweeps`): nonlinear Gauss–Seidel on Σ_t log²(v_t / τ_t),
//     τ_t = q_t · (image volume), one vertex at a time (Gauss–Newton step on its star, exact
//     gradient: v_t is affine in the vertex), every step kept only if the star's energy
//     decreases, no tet of it inverts and the vertex stays in B³. Interior vertices move in
//     space (their star keeps its total volume, so the image keeps filling the ball), boundary
//     vertices (`polish_boundary`) on S² in a tangent chart: the centroid map leaves the outer
//     layer of tets too large and the one below too small, which only boundary moves undo.
//     After the first sweep, a sweep visits only the vertices whose move in the previous one
//     lowered their star's energy by more than 0.1 %, and their neighbours. It is reported as
//     its own stage, like the surface pipeline's area polish.
//     With importance, share balancing follows: the centroid map smooths the mass density
//     over about one ring of the mesh, so a magnified region's image falls short of its share
//     (on hand, 0.83 of it for k = 4 after the OT, 0.92 after the polish) and vertex-mass
//     corrections cannot see it (the shortfall is a split inside the stars of the region's
//     border vertices). The tets are grouped by importance weight (one group per distinct
//     weight, at most 32; else 16 bins of equal tet counts) and the polish is run again with
//     each group's targets τ_t scaled by (wanted share / achieved share) of its group, until
//     every group is within `share_tolerance` (`importance_shares`, `share_rounds`).
//
// Crowding: the sphere map squeezes protrusions by orders of magnitude, so the harmonic image
// of an ear or a limb is a tight cluster of targets that must receive a large share of the
// ball. The OT solver handles this by mass continuation (ball_ot.h: from the masses the cells
// of the image carry towards νᵢ, every stage warm-started, cells never empty;
// `ot_continuation_stages`). Only when that fails too is the OT retried from targets relaxed
// by 20, 80, 320, 1280, 5120 uniform-Laplacian sweeps of F, as the surface pipeline does
// (boundary fixed the first time; then the boundary vertices too, on S², for a sphere map
// whose faces collapsed so that boundary targets coincide); `relaxed_target_sweeps` and a
// warning say so.
//
// logV here is measured against the wanted shares: mean over tets of |log((v_t/Σv)/q_t)|, with
// its SD; without importance it equals metrics' log_volume_mean (volume_distortion.h).
//
// Preconditions: a valid tet mesh (orientation free: tets are oriented positively against the
// source first) whose boundary is a closed genus-0 surface, and a ball boundary map.
// Failure: InputError (codomain not a ball, bad importance weights, a boundary that is not a
// sphere), NumericalError (the harmonic map or the OT failed, e.g. coincident harmonic
// images); remaining inversions are reported in the result and in `warnings`.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <string>
#include <vector>

#include "brenier/core/types.h"
#include "brenier/mesh/tet_mesh.h"
#include "brenier/ot/ball_ot.h"
#include "brenier/ot/semi_discrete_ot.h"
#include "brenier/untangle/untangle.h"
#include "brenier/volume/boundary_map.h"
#include "brenier/volume/volumetric_map.h"

namespace brenier {

struct VolumePreservingOptions {
  BoundaryMapOptions boundary;  ///< the sphere map of the boundary (when not given)
  VolumeSolver harmonic_solver = VolumeSolver::Cholmod;
  /// OT tolerance: max relative cell-mass error (default 1e-6).
  SemiDiscreteOtOptions ot;
  /// Per-tet importance weights (k, finite, > 0): tet t gets the share w_t·V_t / Σ w·V of the
  /// ball. Empty = all 1 (plain volume-preserving map).
  VectorXd tet_importance;
  bool boundary_on_sphere = true;  ///< project boundary centroids radially onto S² (step 3)
  /// OT re-solves with masses corrected by the achieved vertex volumes (0 = the plain
  /// centroid map of step 3). The iterate with the lowest logV is kept. One by default: on
  /// hand, three ended (after repair and polish) at a higher logV than one (0.175 vs 0.173)
  /// with one tet left inverted instead of none, for twice the OT time.
  int mass_corrections = 1;
  double correction_exponent = 1.0;  ///< of the multiplicative correction (1 = full)
  /// Repair, interior pass (step 5c): options of the foldover-free untangler; the reference of
  /// each tet is its input shape (false: its harmonic image) scaled to its wanted volume.
  UntangleOptions untangle = [] {
    UntangleOptions u;
    u.max_outer_iterations = 20;
    u.lbfgs_iterations = 100;
    return u;
  }();
  bool untangle_input_shape = true;
  /// Whole-mesh stage (step 5, before the local passes): every vertex of the OT map moved by
  /// the foldover-free method (untangle/untangle.h), boundary vertices sliding on S² with the
  /// order elements that keep the boundary unfolded, the reference of each tet its input shape
  /// (or harmonic image, as `untangle_input_shape`) scaled to its wanted volume q_t·(image
  /// volume), θ weighted toward volume: the limit minimizer is fold-free and matches volumes
  /// at once. Run when the OT map has inverted tets, for at most the ε-updates of
  /// `global_untangle_options` (the whole mesh: each L-BFGS step costs an evaluation of every
  /// tet); what is still folded then is minimized further on the vertices within
  /// `global_untangle_rings` rings of the inverted tets (the rest fixed, the same energy),
  /// each run with up to `global_untangle_region_outer` ε-updates. Each run is kept if it
  /// leaves fewer inverted tets; once a region held 95 % of the vertices, the larger ones are
  /// not run (they would be the same whole-mesh problem). Off: the local passes alone.
  bool global_untangle = true;
  UntangleOptions global_untangle_options = [] {
    UntangleOptions u;
    u.theta = 0.99;
    u.max_outer_iterations = 10;
    u.lbfgs_iterations = 300;
    u.stop_stage_while_folded = false;
    return u;
  }();
  std::vector<int> global_untangle_rings = {6, 12};
  /// When the whole-mesh stage from the OT map leaves more than this fraction of the tets
  /// inverted or folded (boundary faces), it is run from the harmonic image too, and the
  /// repair goes on from whichever of the two leaves fewer (a tie keeps the OT map;
  /// `repair_start` says which); negative: never. Where the OT map folds far more than the
  /// harmonic map (man: 34 940 inverted tets and 4 146 folded faces against 7 717 and 0), the
  /// stage from the harmonic image leaves fewer (1 417 against 5 781, 3.9 % of the tets).
  /// Where the stage from the OT map leaves few, the crushed harmonic image rarely does
  /// better (armadillo: 13 left, 0.006 %; from its harmonic image, logV 9.2, nothing was
  /// repaired in 106 s).
  double global_untangle_harmonic_start = 1e-3;
  /// Weight of the order elements that keep the sliding boundary unfolded on S² in the
  /// untangler runs of the repair (SlidingConstraints::order_weight: × the mean tet weight).
  /// The whole-mesh run and each region run use `global_untangle_order_weight`; a region run
  /// that leaves boundary faces folded over on S², or repairs nothing, is run again from the
  /// same start with `boundary_order_weight`, and the better of the two is kept; pass c uses
  /// `boundary_order_weight`. The OT map folds many boundary faces (man: 4 146): on man the
  /// weak barrier left 227 tets inverted and 58 faces folded after the whole repair, the
  /// strong one 38 and 1; on armadillo and bunny00 the strong one repaired less (13 → 13
  /// against 13 → 0 in the 12-ring run; 75 → 33 against 75 → 19 in the 6-ring run).
  double global_untangle_order_weight = 1e-2;
  double boundary_order_weight = 1.0;
  int global_untangle_region_outer = 100;
  /// Local repair passes (steps 5a–d) after the whole-mesh stage (false: skipped; whatever is
  /// still inverted is reported).
  bool local_repair = true;
  /// Repair, step 5c: the boundary vertices of the untangled region slide on S² (false: they
  /// stay fixed, which cannot repair a tet whose boundary face is folded on the sphere).
  bool untangle_slide_boundary = true;
  /// Repair, step 5c: a tet that is positive in the image being repaired (volume above 1e-3
  /// of its wanted one) is its own reference (J = I: the untangler leaves what is fine where
  /// it is); only the others get the scaled input (or harmonic) shape. Off by default: on
  /// hand it leaves 1 tet inverted where the scaled input shapes leave none (logV 0.185
  /// against 0.175); on man it is 3× faster (457 s against 1 321 s) but leaves 1 420 inverted
  /// against 1 316.
  bool untangle_current_reference = false;
  /// Repair, step 5f, for what passes a–e leave: the vertices within 2, 3, 4 rings of the
  /// defects untangled (boundary sliding as in c, order weight `boundary_order_weight`) with
  /// each tet's reference its own current shape (an inverted or flat tet: the regular tet of
  /// its |volume|, at least 1e-3 of the mean wanted one), up to `image_untangle_outer`
  /// ε-updates, then kernel moves and step e; the three kept together only if fewer inverted
  /// tets and folded faces remain, in rounds while one helps. Against the image, not the
  /// wanted volumes, it moves only what the defects need; the untangler alone often leaves a
  /// few tets flat (det J ≈ −1e-7) that the kernel moves then lift (man: 22 inverted → 2).
  bool image_untangle = true;
  int image_untangle_outer = 300;
  /// Repair, kernel moves (steps 5a, b, d): rounds over the bad vertices before the set is grown
  /// by one ring.
  int untangle_rounds = 20;
  int untangle_max_rings = 2;
  int polish_sweeps = 100;         ///< local volume polish sweeps (0 = off)
  double polish_tolerance = 1e-5;  ///< stop when logV improves by less than this in a sweep
  bool polish_boundary = true;     ///< the polish also moves boundary vertices (on S²)
  /// Share balancing (with importance): polish rounds with each importance group's targets
  /// scaled by wanted / achieved share, until every group's share is within this relative
  /// tolerance of its wanted share (or after share_rounds rounds).
  double share_tolerance = 0.002;
  int share_rounds = 12;
};

/// Wanted and achieved share of the ball of one importance group (tets of one weight, or of
/// one weight bin for a continuous field; see volume_preserving_map).
struct ImportanceGroupShare {
  double weight_min = 0, weight_max = 0;  ///< importance weights of the group's tets
  Index tets = 0;
  double wanted = 0;    ///< Σ q_t over the group
  double achieved = 0;  ///< Σ signed image volume over the group / total image volume
};

/// One stage of the pipeline measured on its image.
struct VolumePreservingStage {
  std::string name;  ///< "harmonic", "ot", "ot+correction k", "untangle whole mesh", "untangle
                     ///< local moves", "untangle boundary", "untangle interior", "untangle
                     ///< against the image", "polish (k sweeps)", …
  double log_volume_mean = 0, log_volume_sd = 0;
  Index inverted_tets = 0;           ///< signed image volume ≤ 0
  double ot_max_relative_error = 0;  ///< OT stages
  int ot_iterations = 0;
  double seconds = 0;
};

/// One OT solve of the pipeline, kept or not: to which targets, and how it went.
struct VolumeOtAttempt {
  std::string targets;  ///< "harmonic image", "relaxed (k sweeps)", "correction k"
  int iterations = 0, diagrams = 0;
  double max_relative_error = 0, seconds = 0;
  std::string status;   ///< "ok" or the solver's failure
  std::vector<BallOtStage> stages;  ///< the direct Newton run, then the continuation's stages
};

struct VolumePreservingResult {
  BoundaryMap boundary;    ///< the Dirichlet data of the harmonic map
  Points3 harmonic_image;  ///< n×3, F(vᵢ)
  Points3 image;           ///< n×3, the volume-preserving map
  Points3 image_ot;        ///< the kept OT centroid map (after projection), before repair
  Points3 image_before_polish;  ///< after repair, before the polish
  Tetrahedra tets;         ///< the mesh's tets, positively oriented against the source
  Index flipped_source_tets = 0;  ///< tets of the input that were negatively oriented
  VectorXd tet_share;      ///< q_t (Σ = 1)
  VectorXd vertex_mass;    ///< νᵢ of the first OT solve (Σ = 4π/3)

  // OT figures (of the solve whose centroids were kept; iterations and seconds: all solves)
  double ot_max_relative_error = 0, ot_rms_relative_error = 0;
  double ot_cost = 0;      ///< W₂² of that solve
  int ot_iterations = 0, ot_solves = 0;
  int ot_kept_solve = 0;   ///< 0 = the first solve, k = the k-th correction
  int ot_continuation_stages = 0;  ///< mass-continuation stages over all solves (ball_ot.h)
  double ot_seconds = 0;
  std::string ot_start;
  /// > 0 when the OT could not start or converge from the harmonic image (crowding) and its
  /// targets were relaxed by this many uniform-Laplacian sweeps (a warning says so).
  int relaxed_target_sweeps = 0;
  std::vector<VolumeOtAttempt> ot_attempts;  ///< every OT solve, in order

  // repair
  Index inverted_before_repair = 0;  ///< inverted tets of the kept OT map
  Index inverted_tets = 0;           ///< of `image`
  Index inverted_boundary_before_repair = 0;  ///< of those, tets with all 4 vertices on S²
  Index inverted_boundary_tets = 0;  ///< of inverted_tets, tets with all 4 vertices on S²
  /// Boundary faces of `image` folded over on S² (det[a, b, c] ≤ 0 for the outward face):
  /// > 0 means the boundary overlaps itself along the sphere although every tet may be
  /// positive (not injective); a warning says so. The polish never creates one.
  Index folded_boundary_faces = 0;
  long boundary_slide_moves = 0;     ///< kernel moves of boundary vertices (step 5b)
  int untangle_passes = 0;           ///< interior untangler runs (step 5c)
  Index untangle_free_vertices = 0;  ///< free vertices of the last of them
  Index untangle_sliding_vertices = 0;  ///< of those, boundary vertices sliding on S²
  long untangle_lbfgs_iterations = 0;  ///< L-BFGS steps of the untangler runs of steps 5c and 5f
  /// The whole-mesh stage (`global_untangle`; default-constructed when it did not run): the
  /// whole-mesh run's figures, with the region runs' iterations and evaluations added and
  /// inverted_after the image's inverted tets after them all.
  UntangleResult global_untangle;
  int global_untangle_region_runs = 0;
  double global_untangle_seconds = 0;
  /// "ot" or "harmonic image": the start the repair went on from after the whole-mesh stage
  /// (`global_untangle_harmonic_start`; empty when the stage did not run).
  std::string repair_start;
  int image_untangle_runs = 0;       ///< untangler runs of step 5f
  int image_untangle_kept = 0;       ///< of those, kept (fewer defects after them)
  long untangle_moves = 0;           ///< kernel moves of steps 5a, 5d and 5f
  int untangle_rings = 0;            ///< rings the set of those moves was grown by
  long polish_moves = 0;
  int polish_sweeps = 0;     ///< all polish sweeps, share-balancing rounds included
  int share_rounds = 0;      ///< share-balancing rounds run
  /// Per importance group (empty without importance or with one weight): shares of `image`.
  std::vector<ImportanceGroupShare> importance_shares;

  double log_volume_harmonic = 0, log_volume_harmonic_sd = 0;
  double log_volume_ot = 0, log_volume_ot_sd = 0;  ///< of image_ot
  double log_volume_final = 0, log_volume_final_sd = 0;
  double image_volume = 0;  ///< Σ signed tet volumes of `image`
  std::vector<VolumePreservingStage> stages;
  double boundary_seconds = 0, harmonic_seconds = 0, repair_seconds = 0, polish_seconds = 0;
  double seconds = 0;       ///< whole pipeline, boundary map included (when computed here)
  std::vector<std::string> warnings;
};

/// The volume-preserving (with tet_importance: measure-controlled) map of `mesh` onto B³.
VolumePreservingResult volume_preserving_map(const TetMesh& mesh,
                                             const VolumePreservingOptions& options = {});
/// The same with a given ball boundary map (InputError for another codomain).
VolumePreservingResult volume_preserving_map(const TetMesh& mesh, const BoundaryMap& boundary,
                                             const VolumePreservingOptions& options = {});

/// logV of `image` against wanted shares q (k): mean over the tets of non-zero image volume of
/// |log((|v_t|/Σ|v|)/q_t)|; `sd` receives its standard deviation.
double log_volume_deviation(const Points3& image, const Tetrahedra& T, const VectorXd& share,
                            double* sd = nullptr);

/// Tets of `image` with signed volume ≤ 0 (T positively oriented against the source).
Index count_inverted_tets(const Points3& image, const Tetrahedra& T);

}  // namespace brenier

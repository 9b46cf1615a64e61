// volume_preserving_report_json: the figures of a volume-preserving map as JSON.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "brenier/volume/volume_preserving_report.h"

namespace brenier {

nlohmann::json volume_preserving_report_json(const VolumePreservingResult& p,
                                             const std::string& importance_file) {
  nlohmann::json stages = nlohmann::json::array();
  for (const VolumePreservingStage& st : p.stages)
    stages.push_back({{"name", st.name},
                      {"log_volume_mean", st.log_volume_mean},
                      {"log_volume_sd", st.log_volume_sd},
                      {"inverted_tets", st.inverted_tets},
                      {"ot_max_relative_error", st.ot_max_relative_error},
                      {"ot_iterations", st.ot_iterations},
                      {"seconds", st.seconds}});
  nlohmann::json attempts = nlohmann::json::array();
  for (const VolumeOtAttempt& a : p.ot_attempts) {
    nlohmann::json runs = nlohmann::json::array();
    for (const BallOtStage& st : a.stages)
      runs.push_back({{"factor", st.factor},
                      {"spread", st.spread},
                      {"alpha", st.alpha},
                      {"iterations", st.iterations},
                      {"halvings", st.halvings},
                      {"diagrams", st.diagrams},
                      {"max_relative_error", st.max_relative_error},
                      {"seconds", st.seconds},
                      {"status", st.status}});
    attempts.push_back({{"targets", a.targets},
                        {"iterations", a.iterations},
                        {"diagrams", a.diagrams},
                        {"max_relative_error", a.max_relative_error},
                        {"seconds", a.seconds},
                        {"status", a.status},
                        {"newton_runs", runs}});
  }
  const auto lv = [](double mean, double sd) { return nlohmann::json{{"mean", mean}, {"sd", sd}}; };
  nlohmann::json shares = nlohmann::json::array();
  for (const ImportanceGroupShare& g : p.importance_shares)
    shares.push_back({{"weight_min", g.weight_min},
                      {"weight_max", g.weight_max},
                      {"tets", g.tets},
                      {"wanted_share", g.wanted},
                      {"achieved_share", g.achieved}});
  return {{"importance", !importance_file.empty()},
          {"importance_file", importance_file},
          {"ot",
           {{"max_relative_error", p.ot_max_relative_error},
            {"rms_relative_error", p.ot_rms_relative_error},
            {"cost", p.ot_cost},
            {"iterations", p.ot_iterations},
            {"solves", p.ot_solves},
            {"kept_solve", p.ot_kept_solve},
            {"start", p.ot_start},
            {"relaxed_target_sweeps", p.relaxed_target_sweeps},
            {"continuation_stages", p.ot_continuation_stages},
            {"seconds", p.ot_seconds},
            {"attempts", attempts}}},
          {"log_volume",
           {{"harmonic", lv(p.log_volume_harmonic, p.log_volume_harmonic_sd)},
            {"ot", lv(p.log_volume_ot, p.log_volume_ot_sd)},
            {"final", lv(p.log_volume_final, p.log_volume_final_sd)}}},
          {"inverted_before_repair", p.inverted_before_repair},
          {"inverted_tets", p.inverted_tets},
          {"inverted_boundary_before_repair", p.inverted_boundary_before_repair},
          {"inverted_boundary_tets", p.inverted_boundary_tets},
          {"folded_boundary_faces", p.folded_boundary_faces},
          {"boundary_slide_moves", p.boundary_slide_moves},
          {"global_untangle",
           {{"enabled", p.global_untangle.outer_iterations > 0},
            {"inverted_before", p.global_untangle.inverted_before},
            {"inverted_after", p.global_untangle.inverted_after},
            {"order_inverted_after", p.global_untangle.order_inverted_after},
            {"min_det_after", p.global_untangle.min_det_after},
            {"epsilon", p.global_untangle.epsilon},
            {"outer_iterations", p.global_untangle.outer_iterations},
            {"lbfgs_iterations", p.global_untangle.lbfgs_iterations},
            {"evaluations", p.global_untangle.evaluations},
            {"seconds", p.global_untangle_seconds}}},
          {"repair_start", p.repair_start},
          {"image_untangle_runs", p.image_untangle_runs},
          {"image_untangle_kept", p.image_untangle_kept},
          {"untangle_passes", p.untangle_passes},
          {"untangle_free_vertices", p.untangle_free_vertices},
          {"untangle_sliding_vertices", p.untangle_sliding_vertices},
          {"untangle_lbfgs_iterations", p.untangle_lbfgs_iterations},
          {"untangle_moves", p.untangle_moves},
          {"untangle_rings", p.untangle_rings},
          {"polish_moves", p.polish_moves},
          {"polish_sweeps", p.polish_sweeps},
          {"share_rounds", p.share_rounds},
          {"importance_shares", shares},
          {"image_volume", p.image_volume},
          {"flipped_source_tets", p.flipped_source_tets},
          {"stages", stages},
          {"seconds",
           {{"harmonic", p.harmonic_seconds},
            {"ot", p.ot_seconds},
            {"repair", p.repair_seconds},
            {"polish", p.polish_seconds},
            {"total", p.seconds}}},
          {"warnings", p.warnings}};
}

}  // namespace brenier

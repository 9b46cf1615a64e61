// The figures of a volume-preserving map as JSON, one layout for every report that prints them
// (the `brenier volume --method volume-preserving` report, bench_volume --preserving).
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "brenier/volume/volume_preserving.h"

namespace brenier {

/// OT figures, logV (harmonic, OT, final), inverted tets and folded boundary faces, the
/// whole-mesh untangling's and the repair passes' figures, importance shares, every stage and
/// the seconds of `p`; importance_file names the importance input ("" for none).
nlohmann::json volume_preserving_report_json(const VolumePreservingResult& p,
                                             const std::string& importance_file = "");

}  // namespace brenier

#pragma once
// The PNG reports of `molmesh mesh --png` and `molmesh run`: the molecular surface coloured by
// chain or residue class with the reactive patches highlighted, a cut through the volume mesh,
// the quality histograms of paper Fig. 13, and the rate constant against ionic strength.

#include <string>
#include <vector>

#include "mesher/molecule/molecule.hpp"
#include "surface_pipeline.hpp"
#include "volume_pipeline.hpp"

namespace molmesh::cli {

// The molecule's file names for titles: "mache.pqr + fas2.pqr" for a merged complex.
std::string structure_name(const Molecule& molecule);

// Writes PREFIX_surface.png, PREFIX_mesh_cut.png and PREFIX_quality.png and returns their paths.
// The surface is seen from the side of the reactive patches (their area-weighted centroid seen
// from the centre), and the cut is the plane through the centre that contains that direction, so
// an active-site gorge shows in both.
std::vector<std::string> write_mesh_images(const std::string& prefix, const Molecule& molecule,
                                           const SurfaceResult& surface, const VolumeResult& volume);

struct RatePoint {
  double ionic_strength_M = 0.0;
  double rate_per_M_per_min = 0.0;
};

// Writes PREFIX_rates.png (logarithmic rate axis) and returns its path; `uncharged` (M⁻¹ min⁻¹,
// 0: none) is drawn as the reference line without a potential.
std::string write_rate_plot(const std::string& prefix, const std::string& title, const std::vector<RatePoint>& rates,
                            double uncharged);

}  // namespace molmesh::cli

#pragma once
// The parameter file of `molmesh run`: a deal.II ParameterHandler file (.prm) with sections
// Structure, Surface, Volume mesh, Potential, Solver and Output. Every entry is declared with its
// unit, default and meaning, so `annotated_default_parameters()` is a complete, runnable file.
//
// This header is free of deal.II: the command line reads runs through plain structs; only
// run_parameters.cpp includes the ParameterHandler.
//
// Paths. Structure files given relative are taken relative to the parameter file's folder (so
// an example folder can carry its structure), the output prefix relative to the current
// directory (so a run writes where it is started).

#include <string>
#include <utility>
#include <vector>

namespace molmesh {

struct RunStructure {
  std::vector<std::string> input_files;  // absolute or relative to the .prm's folder; merged in order
  std::string format = "auto";           // auto | pdb | pqr | mmcif
  bool run_pdb2pqr = false;              // PDB/mmCIF input: charges and radii from pdb2pqr
  std::string pdb2pqr_executable = "pdb2pqr30";
  std::string pdb2pqr_force_field = "PARSE";
  bool drop_water = true;
  // The surface's representation: atoms, residues or residues:N (beads of N consecutive residues,
  // mesher/molecule/coarse_grain.hpp). Beads shape the surface and the volume mesh only; the
  // potential is always computed from the atoms' charges.
  std::string coarse_grain = "atoms";
};

struct RunSurface {
  std::string model = "gaussian";  // gaussian | characteristic
  double decay = -0.262346;        // Gaussian C (< 0); 0: chosen from the probe radius
  double probe_radius = 0.0;       // Å; the characteristic function's σ, or the σ C is chosen for
  double spacing = 0.8;            // Å
  int flow_steps = 8;
  bool drop_cavities = false;
  int coarsening_levels = 0;          // adaptive contouring above the spacing
  double coarsening_tolerance = 0.2;  // Å
  std::vector<std::string> refinement_regions;  // SPECs kept at the finest level
  double min_component_volume = 0.0;  // Å³
  int threads = 0;
};

struct RunVolumeMesh {
  std::string mesher = "tetgen";     // tetgen | paper
  double outer_radius = 0.0;         // Å; 0: outer_radius_factor × circumradius
  double outer_radius_factor = 3.0;
  double outer_edge_length = 0.0;    // Å; 0: max(0.2 radius, 2 spacing)
  std::vector<std::string> active_sites{"all"};  // SPECs (mesher/tetmesh/active_sites.hpp)
  double max_radius_edge_ratio = 1.6;
  double min_dihedral_deg = 10.0;
  double surface_size_factor = 1.5;
  double active_site_size_factor = 0.75;
  double max_volume = 0.0;  // Å³; 0: none
  int smoothing_sweeps = 3;         // quality improvement, paper section 5 (eq. 23)
  double contract_fraction = 0.01;  // worst share of tetrahedra whose edges are contracted
  int final_sweeps = 1;
  bool exact_surface = false;  // no surface vertex gives way (VolumeOptions::exact_surface)
  bool write_vtu = false;
  bool binary_msh = false;
};

struct RunPotential {
  std::string kind = "none";                  // none | coulomb | apbs
  std::vector<double> ionic_strengths_M{0.0};  // one solve each
  double temperature_K = 298.15;
  double solvent_dielectric = 78.54;
  double solute_dielectric = 2.0;   // APBS
  double ion_radius_A = 2.0;        // APBS
  double probe_radius_A = 1.4;      // APBS solvent probe (srad)
  std::string apbs_executable = "apbs";
  double fine_spacing_A = 1.0;      // APBS fine grid
  double fine_margin_A = 10.0;      // APBS fine grid beyond the atoms
  double coarse_length_factor = 2.0;  // APBS coarse grid edge / outer sphere radius
};

struct RunSolver {
  double diffusion_A2_per_us = 7.8e4;
  double ligand_charge = 1.0;
  unsigned degree = 2;
  std::string outer_condition = "bulk";  // bulk | robin
  unsigned refinements = 0;
  double relative_tolerance = 1e-10;
  bool uncharged_reference = false;  // also solve without potential, for the ratio to it
};

struct RunOutput {
  std::string prefix = "molmesh_run";  // relative to the current directory
  bool write_fields = false;           // VTU of p, u, W and the flux
  bool write_images = true;            // PNG reports (app/report_images.hpp)
};

struct RunParameters {
  std::string parameter_file;  // as given
  RunStructure structure;
  RunSurface surface;
  RunVolumeMesh volume;
  RunPotential potential;
  RunSolver solver;
  RunOutput output;
};

// One "Section/Entry=value" setting given on the command line, applied after the file.
using ParameterOverride = std::pair<std::string, std::string>;

// Parses "Section/Entry=value" (nested sections "A/B/Entry=value"); throws InputError otherwise.
ParameterOverride parse_parameter_override(const std::string& text);

// Reads a parameter file, then applies the overrides. Throws InputError naming the file, the line
// and the entry for unknown entries or sections, values that do not match their pattern, and
// settings that cannot work together (e.g. an APBS potential without charges is found later).
RunParameters read_run_parameters(const std::string& prm_path, const std::vector<ParameterOverride>& overrides = {});

// Every entry with its default and documentation, as a .prm file.
std::string annotated_default_parameters();

}  // namespace molmesh

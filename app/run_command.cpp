// molmesh run FILE.prm: the whole rate-constant workflow from one parameter file (deal.II
// ParameterHandler format, solver/run_parameters.hpp): structure → (pdb2pqr) → molecular
// surface → TetGen volume mesh of the solvent, improved as in paper section 5 (PREFIX.msh) → potential at each ionic strength
// (none, screened Coulomb of the charges, or APBS maps) → steady-state Smoluchowski solve →
// report (PREFIX.json, PREFIX_rates.tsv, the rate table on the terminal).
//
// Choices.
// - Only the solvent is meshed (the solver reads the solvent region alone), which halves TetGen's
//   work on a protein.
// - APBS runs mg-auto: the coarse grid spans the outer sphere (so the focusing boundary values
//   come from a solution, not from a guess), the fine grid covers the atoms with a margin; the
//   fine map is what the solver reads, with the charges' screened Coulomb field at the same
//   ionic strength beyond it (solver/electrostatic_potential.hpp).
// - A failed run leaves none of its files behind, except the log of the external program that
//   failed, which the error names.
// - Serial only: the stages before the solve are not distributed.

#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>

#include "commands.hpp"
#include "json_output.hpp"
#include "mesher/core/atomic_file.hpp"
#include "mesher/core/error.hpp"
#include "mesher/core/mesh_ids.hpp"
#include "mesher/molecule/coarse_grain.hpp"
#include "mesher/molecule/read_structure.hpp"
#include "mesher/tetmesh/tet_mesh_io.hpp"
#include "rate_report.hpp"
#include "report_images.hpp"
#include "resource_usage.hpp"
#include "solver/run_parameters.hpp"
#include "solver_loader.hpp"
#include "stopwatch.hpp"
#include "surface_pipeline.hpp"
#include "tet_mesh_report.hpp"
#include "volume_pipeline.hpp"

namespace molmesh::cli {

namespace {

struct RunArguments {
  std::string prm_path;
  bool print_parameters = false;
  std::vector<std::string> settings;  // SECTION/ENTRY=VALUE
  std::string prefix;                 // overrides Output/Prefix
};

// Files this run wrote; removed again if the run fails, so a failure leaves no partial result.
class WrittenFiles {
 public:
  void add(const std::string& path) { paths_.push_back(path); }
  void keep() { paths_.clear(); }
  // Keeps one file (a failed program's log, which the error message names).
  void keep(const std::string& path) { paths_.erase(std::remove(paths_.begin(), paths_.end(), path), paths_.end()); }
  ~WrittenFiles() {
    for (auto it = paths_.rbegin(); it != paths_.rend(); ++it) {
      std::error_code ignored;
      std::filesystem::remove(*it, ignored);
    }
  }
  const std::vector<std::string>& paths() const { return paths_; }

 private:
  std::vector<std::string> paths_;
};

// Progress on the terminal, with the time since the run started; flushed so a pipe shows it live.
class Progress {
 public:
  void operator()(const std::string& line) const {
    std::printf("[%7.1f s] %s\n", std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count(),
                line.c_str());
    std::fflush(stdout);
  }

 private:
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

std::string format_number(const char* format, double x) {
  char text[64];
  std::snprintf(text, sizeof text, format, x);
  return text;
}

// "0.150" for file names and table rows.
std::string ionic_label(double ionic_strength_M) { return format_number("%.3f", ionic_strength_M); }

// A shell word: single-quoted, with embedded quotes escaped.
std::string shell_quoted(const std::string& word) {
  std::string quoted = "'";
  for (char c : word) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

// The last lines of a log, for error messages.
std::string log_tail(const std::string& path, std::size_t lines) {
  std::ifstream file(path);
  std::vector<std::string> all;
  for (std::string line; std::getline(file, line);) all.push_back(line);
  std::string tail;
  for (std::size_t i = all.size() > lines ? all.size() - lines : 0; i < all.size(); ++i) tail += "\n  " + all[i];
  return tail;
}

// Runs `command` through the shell, its output into `log_path`; returns the exit status (-1 when
// it could not start or was killed).
int run_program(const std::string& command, const std::string& log_path) {
  const std::string log = std::filesystem::absolute(log_path).string();  // the command may change directory
  const int status = std::system(("(" + command + ") > " + shell_quoted(log) + " 2>&1").c_str());
  if (status == -1 || !WIFEXITED(status)) return -1;
  return WEXITSTATUS(status);
}

// pdb2pqr on one PDB/mmCIF file, writing `pqr_path`. Throws InputError naming the log when it fails.
void run_pdb2pqr(const RunStructure& options, const std::string& input, const std::string& pqr_path) {
  const std::string log = pqr_path + ".log";
  const std::string command = shell_quoted(options.pdb2pqr_executable) + " --ff=" + options.pdb2pqr_force_field + " " +
                              shell_quoted(input) + " " + shell_quoted(pqr_path);
  const int status = run_program(command, log);
  if (status != 0 || !std::filesystem::exists(pqr_path)) {
    std::error_code ignored;
    std::filesystem::remove(pqr_path, ignored);
    throw InputError("pdb2pqr failed on " + input + " (" +
                     (status == 127 ? "program '" + options.pdb2pqr_executable + "' not found; set Structure/pdb2pqr executable"
                                    : "exit status " + std::to_string(status)) +
                     "); its log is " + log + ":" + log_tail(log, 8) +
                     "\nfix the structure, or give a PQR file, or set Structure/Run pdb2pqr = false");
  }
}

// Reads every input file (through pdb2pqr where asked) and merges them into one molecule.
Molecule read_molecule(const RunParameters& run, const std::string& prefix, WrittenFiles& written,
                       nlohmann::json& report) {
  Molecule merged;
  report = nlohmann::json::array();
  bool all_charged = true;
  for (const std::string& path : run.structure.input_files) {
    ReadOptions options;
    options.drop_water = run.structure.drop_water;
    options.format = parse_structure_format(run.structure.format);
    if (options.format == StructureFormat::automatic) options.format = format_from_file_name(path);
    std::string source = path;
    if (options.format != StructureFormat::pqr && run.structure.run_pdb2pqr) {
      const std::string stem = std::filesystem::path(path).stem().string();
      source = prefix + "_" + stem + ".pqr";
      run_pdb2pqr(run.structure, path, source);
      written.add(source);
      written.add(source + ".log");
      written.add(prefix + "_" + stem + ".log");  // pdb2pqr's own log, named after its output
      options.format = StructureFormat::pqr;
    }
    Molecule part = read_structure(source, options);
    // Parts of a complex whose files give no chain ids are told apart by their file's stem, so
    // pictures colour them apart and residue selections can name them (residues:fas2:...).
    if (run.structure.input_files.size() > 1)
      for (Atom& atom : part.atoms)
        if (atom.chain.empty()) atom.chain = std::filesystem::path(path).stem().string();
    nlohmann::json entry = describe_molecule(part);
    entry["input"] = path;
    report.push_back(entry);
    all_charged = all_charged && part.has_charges;
    merged.atoms.insert(merged.atoms.end(), part.atoms.begin(), part.atoms.end());
    merged.source += (merged.source.empty() ? "" : " + ") + source;
    merged.radii_source += (merged.radii_source.empty() ? "" : " + ") + part.radii_source;
  }
  merged.has_charges = all_charged;
  return merged;
}

SurfaceOptions surface_options(const RunSurface& s) {
  SurfaceOptions options;
  options.model.kind = s.model;
  if (s.model == "gaussian" && s.decay < 0.0) options.model.decay = s.decay;
  if (s.probe_radius > 0.0 || s.model == "characteristic") options.model.probe = s.probe_radius;
  options.model.threads = s.threads;
  options.spacing = s.spacing;
  options.drop_cavities = s.drop_cavities;
  options.coarsening_levels = s.coarsening_levels;
  options.coarsening_tolerance = s.coarsening_tolerance;
  options.refinement_regions = s.refinement_regions;
  options.min_component_volume = s.min_component_volume;
  options.flow.steps = s.flow_steps;
  options.flow.threads = s.threads;
  return options;
}

// The volume options of the parameter file: the solvent only (see the choices above).
VolumeOptions volume_options(const RunParameters& run) {
  const RunVolumeMesh& v = run.volume;
  VolumeOptions options;
  if (v.outer_radius > 0.0) options.outer_radius = v.outer_radius;
  options.outer_radius_factor = v.outer_radius_factor;
  options.outer_edge = v.outer_edge_length;
  for (const std::string& spec : v.active_sites) options.sites.push_back(parse_active_site(spec));
  options.mesh_interior = false;
  options.tetgen.max_radius_edge_ratio = v.max_radius_edge_ratio;
  options.tetgen.min_dihedral_deg = v.min_dihedral_deg;
  options.tetgen.surface_size_factor = v.surface_size_factor;
  options.tetgen.active_site_size_factor = v.active_site_size_factor;
  options.tetgen.max_volume = v.max_volume;
  options.improvement.smoothing_sweeps = v.smoothing_sweeps;
  options.improvement.contract_fraction = v.contract_fraction;
  options.improvement.final_sweeps = v.final_sweeps;
  options.exact_surface = v.exact_surface;
  options.threads = run.surface.threads;
  options.outer_radius_name = run.parameter_file + ": Volume mesh/Outer radius";
  return options;
}

// The whole molecule as one PQR for APBS (the inputs merged, water dropped as asked).
void write_pqr(const std::string& path, const Molecule& molecule) {
  write_file_atomically(path, [&](std::ostream& out) {
    char line[160];
    int serial = 0;
    for (const Atom& atom : molecule.atoms) {
      std::snprintf(line, sizeof line, "ATOM %6d %-4s %-4s %5d %11.4f %11.4f %11.4f %9.5f %8.4f\n", ++serial,
                    atom.name.empty() ? "X" : atom.name.c_str(),
                    atom.residue_name.empty() ? "UNK" : atom.residue_name.c_str(), atom.residue_number,
                    atom.position.x(), atom.position.y(), atom.position.z(), atom.charge, atom.radius);
      out << line;
    }
    out << "END\n";
  });
}

// Smallest grid count APBS's multigrid accepts (32 k + 1, at least 33) with spacing ≤ `spacing`
// over `length`.
int apbs_points(double length, double spacing) {
  const int needed = int(std::ceil(length / spacing)) + 1;
  int points = 33;
  while (points < needed) points += 32;
  return points;
}

struct ApbsGrids {
  Eigen::Vector3d fine_center = Eigen::Vector3d::Zero();
  Eigen::Vector3d fine_length = Eigen::Vector3d::Zero();
  Eigen::Vector3d coarse_center = Eigen::Vector3d::Zero();
  Eigen::Vector3d coarse_length = Eigen::Vector3d::Zero();
  Eigen::Vector3i points = Eigen::Vector3i::Zero();
};

// Fine grid: the atoms' bounding box plus the margin, with one spacing on every axis. Coarse grid:
// a cube of edge (coarse factor) × b about the outer sphere's centre, never smaller than the fine
// grid. One point count serves both (APBS's mg-auto).
ApbsGrids apbs_grids(const Molecule& molecule, const VolumeResult& mesh, const RunPotential& p) {
  Eigen::Vector3d low = Eigen::Vector3d::Constant(1e300), high = Eigen::Vector3d::Constant(-1e300);
  for (const Atom& atom : molecule.atoms) {
    low = low.cwiseMin(atom.position - Eigen::Vector3d::Constant(atom.radius));
    high = high.cwiseMax(atom.position + Eigen::Vector3d::Constant(atom.radius));
  }
  ApbsGrids grids;
  grids.fine_center = 0.5 * (low + high);
  grids.fine_length = (high - low) + Eigen::Vector3d::Constant(2.0 * p.fine_margin_A);
  grids.coarse_center = mesh.center;
  grids.coarse_length = Eigen::Vector3d::Constant(p.coarse_length_factor * mesh.outer_radius).cwiseMax(grids.fine_length);
  for (int axis = 0; axis < 3; ++axis) grids.points[axis] = apbs_points(grids.fine_length[axis], p.fine_spacing_A);
  // The solver reads maps with one spacing on every axis: stretch the shorter axes to it.
  double spacing = 0.0;
  for (int axis = 0; axis < 3; ++axis) spacing = std::max(spacing, grids.fine_length[axis] / (grids.points[axis] - 1));
  // Rounded up to a thousandth of an Å so that APBS, which derives each axis's spacing from its
  // length, writes the same spacing on every axis.
  spacing = std::ceil(spacing * 1000.0) / 1000.0;
  for (int axis = 0; axis < 3; ++axis) grids.fine_length[axis] = spacing * (grids.points[axis] - 1);
  grids.coarse_length = grids.coarse_length.cwiseMax(grids.fine_length);
  return grids;
}

std::string vector_text(const Eigen::Vector3d& v) {
  return format_number("%.4f", v.x()) + " " + format_number("%.4f", v.y()) + " " + format_number("%.4f", v.z());
}

// An APBS input: linearised Poisson–Boltzmann, mg-auto focusing, the potential map written as
// `map_stem`.dx.
std::string apbs_input(const std::string& pqr_name, const std::string& map_stem, const ApbsGrids& grids,
                       const RunPotential& p, double ionic_strength_M) {
  std::ostringstream in;
  in << "# APBS input written by molmesh run: the potential (kT/e) at ionic strength " << ionic_label(ionic_strength_M)
     << " M\nread\n  mol pqr " << pqr_name << "\nend\nelec name potential\n  mg-auto\n"
     << "  dime " << grids.points.x() << " " << grids.points.y() << " " << grids.points.z() << "\n"
     << "  cglen " << vector_text(grids.coarse_length) << "\n  cgcent " << vector_text(grids.coarse_center) << "\n"
     << "  fglen " << vector_text(grids.fine_length) << "\n  fgcent " << vector_text(grids.fine_center) << "\n"
     << "  mol 1\n  lpbe\n  bcfl sdh\n";
  if (ionic_strength_M > 0.0)
    for (int charge : {1, -1})
      in << "  ion charge " << charge << " conc " << ionic_strength_M << " radius " << p.ion_radius_A << "\n";
  in << "  pdie " << p.solute_dielectric << "\n  sdie " << p.solvent_dielectric << "\n"
     << "  chgm spl2\n  srfm smol\n  srad " << p.probe_radius_A << "\n  swin 0.3\n  sdens 10.0\n"
     << "  temp " << p.temperature_K << "\n  calcenergy no\n  calcforce no\n"
     << "  write pot dx " << map_stem << "\nend\nquit\n";
  return in.str();
}

// Runs APBS for one ionic strength in `directory` (which holds `pqr_name`); returns the map's path.
std::string run_apbs(const std::string& directory, const std::string& pqr_name, const ApbsGrids& grids,
                     const RunPotential& p, double ionic_strength_M, WrittenFiles& written) {
  const std::string stem = "potential_I" + ionic_label(ionic_strength_M);
  const std::string input = directory + "/" + stem + ".in";
  const std::string log = directory + "/" + stem + ".log";
  const std::string map = directory + "/" + stem + ".dx";
  write_file_atomically(input, [&](std::ostream& out) { out << apbs_input(pqr_name, stem, grids, p, ionic_strength_M); });
  written.add(input);
  written.add(log);
  written.add(map);
  const std::string command = "cd " + shell_quoted(directory) + " && " + shell_quoted(p.apbs_executable) + " " +
                              shell_quoted(stem + ".in");
  const int status = run_program(command, log);
  // APBS builds with MPI support name the map after the process: STEM-PE0.dx.
  const std::string process_map = directory + "/" + stem + "-PE0.dx";
  if (status == 0 && !std::filesystem::exists(map) && std::filesystem::exists(process_map))
    std::filesystem::rename(process_map, map);
  written.add(directory + "/io.mc");  // APBS's own log
  if (status != 0 || !std::filesystem::exists(map)) {
    written.keep(log);
    throw InputError("APBS failed at ionic strength " + ionic_label(ionic_strength_M) + " M (" +
                     (status == 127 ? "program '" + p.apbs_executable + "' not found; set Potential/APBS executable"
                                    : status == 0 ? std::string("no map ") + map + " written"
                                                  : "exit status " + std::to_string(status)) +
                     "); its log is " + log + ":" + log_tail(log, 8));
  }
  return map;
}

SmoluchowskiParameters solver_parameters(const RunSolver& s) {
  SmoluchowskiParameters parameters;
  parameters.diffusion_A2_per_us = s.diffusion_A2_per_us;
  parameters.ligand_charge = s.ligand_charge;
  parameters.degree = s.degree;
  parameters.outer_condition =
      s.outer_condition == "robin" ? OuterBoundaryCondition::asymptotic_robin : OuterBoundaryCondition::bulk_density;
  parameters.refinements = s.refinements;
  parameters.relative_tolerance = s.relative_tolerance;
  return parameters;
}

nlohmann::json parameters_json(const RunParameters& run) {
  return {{"structure",
           {{"input_files", run.structure.input_files},
            {"format", run.structure.format},
            {"run_pdb2pqr", run.structure.run_pdb2pqr},
            {"pdb2pqr_force_field", run.structure.pdb2pqr_force_field},
            {"drop_water", run.structure.drop_water},
            {"coarse_grain", run.structure.coarse_grain}}},
          {"surface",
           {{"model", run.surface.model},
            {"decay_C", run.surface.decay},
            {"probe_radius_A", run.surface.probe_radius},
            {"spacing_A", run.surface.spacing},
            {"flow_steps", run.surface.flow_steps},
            {"drop_cavities", run.surface.drop_cavities},
            {"coarsening_levels", run.surface.coarsening_levels},
            {"coarsening_tolerance_A", run.surface.coarsening_tolerance},
            {"refinement_regions", run.surface.refinement_regions},
            {"threads", run.surface.threads}}},
          {"volume_mesh",
           {{"outer_radius_A", run.volume.outer_radius},
            {"mesher", run.volume.mesher},
            {"outer_radius_factor", run.volume.outer_radius_factor},
            {"active_sites", run.volume.active_sites},
            {"max_radius_edge_ratio", run.volume.max_radius_edge_ratio},
            {"min_dihedral_deg", run.volume.min_dihedral_deg},
            {"surface_size_factor", run.volume.surface_size_factor},
            {"active_site_size_factor", run.volume.active_site_size_factor},
            {"max_volume_A3", run.volume.max_volume},
            {"smooth_iterations", run.volume.smoothing_sweeps},
            {"contract_worst", run.volume.contract_fraction},
            {"final_smooth_iterations", run.volume.final_sweeps},
            {"exact_surface", run.volume.exact_surface},
            {"binary_msh", run.volume.binary_msh}}},
          {"potential",
           {{"kind", run.potential.kind},
            {"ionic_strengths_M", run.potential.ionic_strengths_M},
            {"temperature_K", run.potential.temperature_K},
            {"solvent_dielectric", run.potential.solvent_dielectric},
            {"solute_dielectric", run.potential.solute_dielectric},
            {"ion_radius_A", run.potential.ion_radius_A},
            {"solvent_probe_radius_A", run.potential.probe_radius_A},
            {"apbs_fine_grid_spacing_A", run.potential.fine_spacing_A},
            {"apbs_fine_grid_margin_A", run.potential.fine_margin_A},
            {"apbs_coarse_grid_factor", run.potential.coarse_length_factor}}},
          {"solver",
           {{"diffusion_A2_per_us", run.solver.diffusion_A2_per_us},
            {"ligand_charge_e", run.solver.ligand_charge},
            {"degree", run.solver.degree},
            {"outer_condition", run.solver.outer_condition},
            {"refinements", run.solver.refinements},
            {"relative_tolerance", run.solver.relative_tolerance},
            {"uncharged_reference", run.solver.uncharged_reference}}},
          {"output",
           {{"prefix", run.output.prefix},
            {"write_fields", run.output.write_fields},
            {"write_images", run.output.write_images}}}};
}

// "APBS potential, z = +1" for plot titles.
std::string potential_title(const RunParameters& run) {
  const std::string kind = run.potential.kind == "apbs" ? "APBS potential" :
                           run.potential.kind == "coulomb" ? "screened Coulomb potential" : "no potential";
  return kind + ", ligand charge " + format_number("%+g", run.solver.ligand_charge);
}

// One row of the rate table.
struct RateRow {
  double ionic_strength_M = 0.0;
  nlohmann::json solve;  // solve_summary()
  double total = 0.0, infinite_outer = 0.0;  // Å³/µs
  double bjerrum_length_A = 0.0, debye_length_A = INFINITY;
};

void write_rate_table(const std::string& path, const std::vector<RateRow>& rows, double uncharged) {
  write_file_atomically(path, [&](std::ostream& out) {
    out << "ionic_strength_M\tk_A3_per_us\tk_per_M_per_s\tk_per_M_per_min\tk_infinite_outer_per_M_per_min"
           "\tratio_to_uncharged\tdofs\titerations\n";
    for (const RateRow& row : rows)
      out << row.ionic_strength_M << "\t" << row.total << "\t" << per_molar_per_second(row.total) << "\t"
          << per_molar_per_minute(row.total) << "\t" << per_molar_per_minute(row.infinite_outer) << "\t"
          << (uncharged > 0.0 ? row.total / uncharged : NAN) << "\t" << row.solve["dofs"] << "\t"
          << row.solve["iterations"] << "\n";
  });
}

void print_rate_table(const std::vector<RateRow>& rows, double uncharged) {
  std::printf("\nrate constants (total over the reactive patches):\n");
  std::printf("  %-8s %14s %16s %22s %10s\n", "I (M)", "k (A^3/us)", "k (M^-1 min^-1)", "k, b->inf (M^-1 min^-1)",
              uncharged > 0.0 ? "k/k(z=0)" : "");
  for (const RateRow& row : rows) {
    std::printf("  %-8s %14.6g %16.4g %22.4g", ionic_label(row.ionic_strength_M).c_str(), row.total,
                per_molar_per_minute(row.total), per_molar_per_minute(row.infinite_outer));
    if (uncharged > 0.0) std::printf(" %10.3f", row.total / uncharged);
    std::printf("\n");
  }
  if (uncharged > 0.0)
    std::printf("  %-8s %14.6g %16.4g   (no potential)\n", "z=0", uncharged, per_molar_per_minute(uncharged));
}

void run(const RunArguments& args) {
  if (args.print_parameters) {
    std::cout << solver().annotated_default_parameters();
    return;
  }
  if (args.prm_path.empty()) throw InputError("molmesh run needs a parameter file (or --print-parameters for one)");
  std::vector<ParameterOverride> overrides;
  for (const std::string& setting : args.settings) overrides.push_back(solver().parse_parameter_override(setting));
  RunParameters run = solver().read_run_parameters(args.prm_path, overrides);
  if (!args.prefix.empty()) run.output.prefix = args.prefix;
  const std::string& prefix = run.output.prefix;
  const std::filesystem::path directory = std::filesystem::path(prefix).parent_path();
  if (!directory.empty() && !std::filesystem::is_directory(directory))
    throw InputError("cannot create output file " + prefix + ".json: no directory " + directory.string() +
                     " (create it, or change Output/Prefix)");
  for (const double ionic_strength : run.potential.ionic_strengths_M)
    check_solvent({run.potential.temperature_K, run.potential.solvent_dielectric, ionic_strength});
  if (run.potential.kind != "none" && run.solver.ligand_charge == 0.0)
    std::printf("note: Solver/Ligand charge is 0, so the potential has no effect\n");

  const SolverMpi mpi;
  const Progress progress;
  WrittenFiles written;
  Stopwatch clock;
  nlohmann::json timings;   // seconds per stage (numbers only)
  nlohmann::json details;   // the stages' parts

  progress("reading " + std::to_string(run.structure.input_files.size()) + " structure file(s)");
  nlohmann::json inputs;
  const Molecule molecule = read_molecule(run, prefix, written, inputs);
  timings["read"] = clock.lap();
  if (run.potential.kind != "none" && !molecule.has_charges)
    throw InputError(run.parameter_file + ": Potential/Kind = " + run.potential.kind +
                     " needs charges, and " + molecule.source + " has none; give PQR input or set Structure/Run pdb2pqr = true");
  std::vector<PointCharge> charges;
  if (run.potential.kind != "none") charges = point_charges(molecule, molecule.source);
  // Beads shape the surface and the mesh; the potential keeps the atoms' charges.
  const int residues_per_bead = parse_coarse_grain_level(run.structure.coarse_grain);
  const Molecule beads = residues_per_bead > 0 ? residue_beads(molecule, residues_per_bead) : Molecule{};
  const Molecule& surface_model = residues_per_bead > 0 ? beads : molecule;
  if (residues_per_bead > 0) progress(std::to_string(beads.atoms.size()) + " beads of " + run.structure.coarse_grain);
  progress(std::to_string(molecule.atoms.size()) + " atoms; building the molecular surface at spacing " +
           format_number("%.3g", run.surface.spacing) + " A");

  SurfaceResult surface;
  VolumeResult solvent;
  if (run.volume.mesher == "paper") {
    solvent = build_octree_mesh(surface_model, surface_options(run.surface), volume_options(run), surface);
    // One octree gives the surface and the solvent; the surface's own stages are timed inside.
    const double surface_seconds = surface_stage_seconds(surface);
    timings["surface"] = surface_seconds;
    timings["volume_mesh"] = clock.lap() - surface_seconds;
    details["surface"] = surface.timings;
    details["volume_mesh"] = solvent.timings;
  } else {
    surface = build_molecular_surface(surface_model, surface_options(run.surface));
    timings["surface"] = clock.lap();
    details["surface"] = surface.timings;
    progress("surface: " + std::to_string(surface.mesh.vertices.size()) + " vertices, " +
             std::to_string(surface.mesh.triangles.size()) + " triangles; meshing the solvent with TetGen");
    solvent = build_volume_mesh(surface_model, surface, run.surface.spacing, volume_options(run));
    timings["volume_mesh"] = clock.lap();
    details["volume_mesh"] = solvent.timings;
  }
  const std::string mesh_path = prefix + ".msh";
  const MshEncoding encoding = run.volume.binary_msh ? MshEncoding::binary : MshEncoding::ascii;
  if (solvent.memory == MemoryUse::low) write_tet_msh_spilling(mesh_path, solvent.mesh, encoding);
  else write_tet_msh(mesh_path, solvent.mesh, encoding);
  written.add(mesh_path);
  if (run.volume.write_vtu) {
    write_tet_vtu(prefix + "_mesh.vtu", solvent.mesh, solvent.qualities.fields);
    written.add(prefix + "_mesh.vtu");
  }
  timings["write_mesh"] = clock.lap();
  progress("volume mesh: " + std::to_string(solvent.mesh.vertices.size()) + " vertices, " +
           std::to_string(solvent.mesh.tets.size()) + " tetrahedra, outer sphere radius " +
           format_number("%.1f", solvent.outer_radius) + " A; wrote " + mesh_path);
  for (const auto& site : solvent.sites) {
    const double area = double(site["area_A2"]);
    progress("  " + std::string(site["name"]) + " (" + std::string(site["spec"]) + "): " +
             std::to_string(int(site["faces"])) + " triangles, " + format_number("%.1f", area) + " A^2");
    if (area < 1.0)
      std::printf("warning: reactive patch %s has an area of only %.3g A^2; check its definition\n",
                  std::string(site["name"]).c_str(), area);
  }

  if (run.output.write_images) {
    for (const std::string& image : write_mesh_images(prefix, surface_model, surface, solvent)) written.add(image);
    timings["images"] = clock.lap();
    progress("wrote " + prefix + "_surface.png, " + prefix + "_mesh_cut.png and " + prefix + "_quality.png");
  }

  std::string apbs_directory, pqr_name;
  ApbsGrids grids;
  if (run.potential.kind == "apbs") {
    apbs_directory = prefix + "_apbs";
    if (!std::filesystem::is_directory(apbs_directory)) {
      std::filesystem::create_directories(apbs_directory);
      written.add(apbs_directory);
    }
    pqr_name = "molecule.pqr";
    write_pqr(apbs_directory + "/" + pqr_name, molecule);
    written.add(apbs_directory + "/" + pqr_name);
    grids = apbs_grids(molecule, solvent, run.potential);
  }

  const SmoluchowskiParameters base = solver_parameters(run.solver);
  std::vector<RateRow> rows;
  double apbs_seconds = 0.0, solve_seconds = 0.0;
  nlohmann::json per_row_timings = nlohmann::json::object();
  for (const double ionic_strength : run.potential.ionic_strengths_M) {
    const Solvent solvent_constants{run.potential.temperature_K, run.potential.solvent_dielectric, ionic_strength};
    std::vector<std::string> maps;
    nlohmann::json row_timings;
    if (run.potential.kind == "apbs") {
      progress("APBS at " + ionic_label(ionic_strength) + " M (grid " + std::to_string(grids.points.x()) + "x" +
               std::to_string(grids.points.y()) + "x" + std::to_string(grids.points.z()) + ", fine spacing " +
               format_number("%.2f", grids.fine_length.maxCoeff() / (grids.points.maxCoeff() - 1)) + " A)");
      maps.push_back(run_apbs(apbs_directory, pqr_name, grids, run.potential, ionic_strength, written));
      row_timings["apbs"] = clock.lap();
      apbs_seconds += double(row_timings["apbs"]);
    }
    const auto potential = build_potential(maps, charges, solvent_constants);
    SmoluchowskiParameters parameters = base;
    if (run.output.write_fields) {
      parameters.output_prefix = prefix + "_I" + ionic_label(ionic_strength);
      written.add(parameters.output_prefix + ".vtu");
    }
    progress("solving the Smoluchowski equation at " + ionic_label(ionic_strength) + " M (P" +
             std::to_string(parameters.degree) + ", potential: " + potential->describe() + ")");
    const SmoluchowskiResult result = solver().solve_smoluchowski(mesh_path, *potential, parameters);
    row_timings["solve"] = clock.lap();
    solve_seconds += double(row_timings["solve"]);
    RateRow row;
    row.ionic_strength_M = ionic_strength;
    row.solve = solve_summary(result);
    row.total = result.levels.back().total_A3_per_us;
    row.infinite_outer = result.levels.back().infinite_outer_A3_per_us;
    row.bjerrum_length_A = solvent_constants.bjerrum_length_A();
    if (ionic_strength > 0.0) row.debye_length_A = 1.0 / solvent_constants.inverse_debye_length_per_A();
    print_rates(result);
    progress("k = " + format_number("%.4g", per_molar_per_minute(row.total)) + " M^-1 min^-1 at " +
             ionic_label(ionic_strength) + " M");
    per_row_timings[ionic_label(ionic_strength)] = row_timings;
    rows.push_back(std::move(row));
  }
  timings["apbs"] = apbs_seconds;
  timings["solve"] = solve_seconds;
  details["per_ionic_strength"] = per_row_timings;

  double uncharged = 0.0;
  nlohmann::json uncharged_summary;
  if (run.solver.uncharged_reference) {
    progress("solving without the potential (the reference for the electrostatic enhancement)");
    const ZeroPotential zero;
    const SmoluchowskiResult result = solver().solve_smoluchowski(mesh_path, zero, base);
    uncharged = result.levels.back().total_A3_per_us;
    uncharged_summary = solve_summary(result);
    timings["solve_uncharged"] = clock.lap();
  }

  nlohmann::json table = nlohmann::json::array();
  for (const RateRow& row : rows) {
    nlohmann::json entry = row.solve;
    entry["ionic_strength_M"] = row.ionic_strength_M;
    entry["bjerrum_length_A"] = row.bjerrum_length_A;
    entry["debye_length_A"] = std::isfinite(row.debye_length_A) ? nlohmann::json(row.debye_length_A) : nlohmann::json();
    if (uncharged > 0.0) entry["ratio_to_uncharged"] = row.total / uncharged;
    table.push_back(entry);
  }
  double total_seconds = 0.0;
  for (const char* stage : {"read", "surface", "volume_mesh", "write_mesh", "images", "apbs", "solve", "solve_uncharged"})
    if (timings.contains(stage)) total_seconds += double(timings[stage]);
  timings["total"] = total_seconds;

  // The first ionic strength's solve is the summary's headline (rate_constant, dofs, iterations).
  nlohmann::json summary = rows.front().solve;
  summary["timings_s"] = timings;
  summary["peak_memory_MB"] = peak_memory_bytes() / 1e6;
  summary["timings_detail_s"] = details;
  summary["solver_timings_s"] = rows.front().solve["timings_s"];
  summary["parameter_file"] = run.parameter_file;
  summary["parameters"] = parameters_json(run);
  summary["molecule"] = describe_molecule(molecule);
  if (residues_per_bead > 0) summary["beads"] = describe_molecule(beads);
  summary["inputs"] = inputs;
  summary["model"] = surface.model_report;
  summary["surface"] = surface_section(surface);
  summary["volume"] = solvent.volume;
  summary["active_sites"] = solvent.sites;
  summary["mesh_file"] = mesh_path;
  summary["ionic_strength_M"] = rows.front().ionic_strength_M;
  summary["bjerrum_length_A"] = rows.front().bjerrum_length_A;
  summary["rate_table"] = table;
  if (uncharged > 0.0) summary["uncharged"] = uncharged_summary;
  if (run.potential.kind == "apbs")
    summary["apbs"] = {{"directory", apbs_directory},
                       {"dime", {grids.points.x(), grids.points.y(), grids.points.z()}},
                       {"fine_length_A", {grids.fine_length.x(), grids.fine_length.y(), grids.fine_length.z()}},
                       {"fine_center_A", {grids.fine_center.x(), grids.fine_center.y(), grids.fine_center.z()}},
                       {"coarse_length_A", {grids.coarse_length.x(), grids.coarse_length.y(), grids.coarse_length.z()}},
                       {"coarse_center_A", {grids.coarse_center.x(), grids.coarse_center.y(), grids.coarse_center.z()}},
                       {"beyond_maps", "screened Coulomb of the PQR charges at the same ionic strength"}};
  const bool all_rates_positive =
      std::all_of(rows.begin(), rows.end(), [](const RateRow& row) { return row.total > 0.0; });
  if (run.output.write_images && rows.size() >= 2 && !all_rates_positive)
    std::printf("note: no %s_rates.png: its logarithmic axis cannot show a rate of 0\n", prefix.c_str());
  if (run.output.write_images && rows.size() >= 2 && all_rates_positive) {
    std::vector<RatePoint> points;
    for (const RateRow& row : rows) points.push_back({row.ionic_strength_M, per_molar_per_minute(row.total)});
    const std::string title = structure_name(molecule) + ": rate constant, " + potential_title(run);
    written.add(write_rate_plot(prefix, title, points, per_molar_per_minute(uncharged)));
  }
  const std::string table_path = prefix + "_rates.tsv";
  write_rate_table(table_path, rows, uncharged);
  written.add(table_path);
  write_json(prefix + ".json", summary);
  written.keep();

  print_rate_table(rows, uncharged);
  std::printf("\ntimes: read %.2f s, surface %.2f s, volume mesh %.2f s, mesh file %.2f s, images %.2f s, APBS %.2f s, "
              "solve %.2f s; total %.1f s\n",
              double(timings["read"]), double(timings["surface"]), double(timings["volume_mesh"]),
              double(timings["write_mesh"]), timings.value("images", 0.0), apbs_seconds, solve_seconds + (timings.contains("solve_uncharged")
                                                                                 ? double(timings["solve_uncharged"])
                                                                                 : 0.0),
              total_seconds);
  std::printf("peak memory %.0f MB\n", peak_memory_bytes() / 1e6);
  std::printf("wrote %s.json, %s, %s\n", prefix.c_str(), table_path.c_str(), mesh_path.c_str());
}

}  // namespace

void register_run_command(CLI::App& app) {
  auto args = std::make_shared<RunArguments>();
  auto* command = app.add_subcommand(
      "run", "The whole workflow from a parameter file: structure, surface, volume mesh, potential, rate constants");
  command->add_option("FILE", args->prm_path, "Parameter file (.prm, deal.II ParameterHandler format)")
      ->check(CLI::ExistingFile);
  command->add_flag("--print-parameters", args->print_parameters,
                    "Write a complete annotated parameter file with every default to standard output");
  command->add_option("--set", args->settings,
                      "SECTION/ENTRY=VALUE: override one entry of the file (repeatable), e.g. "
                      "--set \"Potential/Ionic strengths=0.15\"");
  command->add_option("-o,--output", args->prefix, "Output prefix (overrides Output/Prefix)");
  command->callback([args] { run(*args); });
}

}  // namespace molmesh::cli

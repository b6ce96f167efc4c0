#include "solver/run_parameters.hpp"

#include <deal.II/base/exceptions.h>
#include <deal.II/base/parameter_handler.h>
#include <deal.II/base/utilities.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "mesher/core/error.hpp"
#include "mesher/molecule/coarse_grain.hpp"

namespace molmesh {

namespace {

using dealii::ParameterHandler;
namespace Patterns = dealii::Patterns;

constexpr double unbounded = std::numeric_limits<double>::max();

void declare_structure(ParameterHandler& prm) {
  prm.enter_subsection("Structure");
  prm.declare_entry("Input files", "/usr/share/apbs/examples/misc/mache.pqr",
                    Patterns::List(Patterns::Anything(), 1),
                    "Structure files (PDB, PQR, mmCIF; plain or gzipped), comma-separated; several are merged "
                    "into one molecule (a complex). Relative paths are relative to this file's folder.");
  prm.declare_entry("Format", "auto", Patterns::Selection("auto|pdb|pqr|mmcif"),
                    "File format; auto: from each file name's extension.");
  prm.declare_entry("Run pdb2pqr", "false", Patterns::Bool(),
                    "For PDB/mmCIF input: protonate and assign charges and radii with pdb2pqr (needed for any "
                    "potential; PQR input already has them). The PQR is written as PREFIX_<name>.pqr.");
  prm.declare_entry("pdb2pqr executable", "pdb2pqr30", Patterns::Anything(), "pdb2pqr program (pdb2pqr 3.x).");
  prm.declare_entry("pdb2pqr force field", "PARSE", Patterns::Selection("AMBER|CHARMM|PARSE|TYL06|PEOEPB|SWANSON"),
                    "pdb2pqr force field for charges and radii.");
  prm.declare_entry("Drop water", "true", Patterns::Bool(), "Leave out water molecules.");
  prm.declare_entry("Coarse grain", "atoms", Patterns::Anything(),
                    "Representation of the surface for large assemblies: atoms, residues (one bead per residue) "
                    "or residues:N (one bead per N consecutive residues of a chain). Beads shape the surface and "
                    "the mesh only (choose Surface/Decay C for them, around -0.5 for residues); the potential "
                    "comes from the atoms' charges, and atom-name selections of active sites match no bead.");
  prm.leave_subsection();
}

void declare_surface(ParameterHandler& prm) {
  prm.enter_subsection("Surface");
  prm.declare_entry("Model", "gaussian", Patterns::Selection("gaussian|characteristic"),
                    "Implicit solvation volume model: gaussian (the Gaussian density of the meshing paper, eq. 5) "
                    "or characteristic (the probe-inflated characteristic function, eq. 1).");
  prm.declare_entry("Decay C", "-0.262346", Patterns::Double(-unbounded, 0.0),
                    "Gaussian decay constant C < 0 (eq. 5); 0 chooses C_max for the probe radius below (paper "
                    "section 3, about a minute for a protein). -0.262346 is the paper's C_max for mAChE at 2 A.");
  prm.declare_entry("Probe radius", "0", Patterns::Double(0.0),
                    "Probe radius sigma, A: of the characteristic function, or the one C is chosen for when "
                    "Decay C is 0.");
  prm.declare_entry("Spacing", "0.8", Patterns::Double(1e-3),
                    "Grid spacing H of the dual contouring, A: the finest scale of the surface mesh.");
  prm.declare_entry("Flow steps", "8", Patterns::Integer(0, 10000),
                    "Steps of the surface diffusion flow (paper eqs. 18-22), then projection onto the level set; "
                    "0 leaves the contoured surface as it is.");
  prm.declare_entry("Drop cavities", "false", Patterns::Bool(),
                    "Leave out internal cavities (they are unreachable from the bulk anyway; the solver drops "
                    "unreachable solvent).");
  prm.declare_entry("Coarsening levels", "0", Patterns::Integer(0, 3),
                    "Adaptive contouring (paper section 4.1): cells up to 2^L times the spacing where the surface "
                    "is simple and flat within the coarsening tolerance; 0 keeps every cell at the spacing.");
  prm.declare_entry("Coarsening tolerance", "0.2", Patterns::Double(1e-6),
                    "Largest distance between a coarsened cell's vertex and the tangent plane at any finest-level "
                    "crossing in it, A.");
  prm.declare_entry("Refinement regions", "", Patterns::List(Patterns::Anything(), 0, 1000, ";"),
                    "Where the surface keeps the finest level, ';'-separated: sphere:x,y,z,r (A) or "
                    "residues:[CHAIN:]N1,N2,... (their atoms grown by 3 A); empty for none.");
  prm.declare_entry("Min component volume", "0", Patterns::Double(0.0),
                    "Leave out surface components enclosing less than this volume, A^3.");
  prm.declare_entry("Threads", "0", Patterns::Integer(0, 4096), "Worker threads of the surface stages (0: all cores).");
  prm.leave_subsection();
}

void declare_volume_mesh(ParameterHandler& prm) {
  prm.enter_subsection("Volume mesh");
  prm.declare_entry("Mesher", "tetgen", Patterns::Selection("tetgen|paper"),
                    "tetgen: TetGen's constrained Delaunay mesh of the contoured surface; paper: the octree "
                    "primal extraction of the meshing paper's section 4.2.2, surface and solvent from one octree "
                    "(Surface/Coarsening levels must be 0). The TetGen bounds below apply to tetgen only.");
  prm.declare_entry("Outer radius", "0", Patterns::Double(0.0),
                    "Radius b of the outer sphere S0 (bulk boundary), A; 0: Outer radius factor times the "
                    "molecular surface's circumradius about the atoms' centre.");
  prm.declare_entry("Outer radius factor", "3", Patterns::Double(1.01, 1000.0),
                    "b as a multiple of the circumradius, when Outer radius is 0. The infinite-outer-sphere "
                    "rate corrects for a finite b where the potential has decayed there.");
  prm.declare_entry("Outer edge length", "0", Patterns::Double(0.0),
                    "Edge length of the outer sphere's triangles, A; 0: max(0.2 b, 2 spacing).");
  prm.declare_entry("Active sites", "all", Patterns::List(Patterns::Anything(), 1, 1000, ";"),
                    "Reactive patches, boundary ids 10, 11, ..., separated by ';'. Each is: all | "
                    "sphere:x,y,z,r (triangles with all vertices inside the ball, A) | residues:[CHAIN:]N1,N2,... "
                    "(triangles whose vertices all belong to atoms of those residues; ranges N1-N2).");
  prm.declare_entry("Max radius edge ratio", "1.6", Patterns::Double(1.05, 100.0),
                    "TetGen quality bound on circumradius / shortest edge.");
  prm.declare_entry("Min dihedral", "10", Patterns::Double(0.0, 30.0), "TetGen bound on dihedral angles, degrees.");
  prm.declare_entry("Surface size factor", "1.5", Patterns::Double(0.1, 100.0),
                    "Target element size at the molecular surface, in units of its local edge length.");
  prm.declare_entry("Active site size factor", "0.75", Patterns::Double(0.1, 100.0),
                    "The same on active sites, where the reactive flux is computed.");
  prm.declare_entry("Max volume", "0", Patterns::Double(0.0),
                    "Upper bound on TetGen's tetrahedra's volume, A^3 (0: none); S0's triangles and the sizes "
                    "shrink to allow it. Mesher tetgen only.");
  prm.declare_entry("Smooth iterations", "3", Patterns::Integer(0, 1000),
                    "Quality improvement (meshing paper, section 5): sweeps moving each interior vertex to the "
                    "mass centre of its star (eq. 23), refused where a tetrahedron would invert or its star's "
                    "worst element get worse. 0 here and in Contract worst: no improvement.");
  prm.declare_entry("Contract worst", "0.01", Patterns::Double(0.0, 1.0),
                    "Fraction of the worst tetrahedra (by Joe-Liu parameter and by dihedral angle) whose interior "
                    "edges are contracted where that improves them.");
  prm.declare_entry("Final smooth iterations", "1", Patterns::Integer(0, 1000),
                    "Relocation sweeps after the contraction.");
  prm.declare_entry("Exact surface", "false", Patterns::Bool(),
                    "Keep every molecular-surface vertex on the flowed surface. By default the few corners of a "
                    "tetrahedron below 10 degrees that no remeshing lifts step off it along its normal, by at most "
                    "half a cell (where the surface folds over a short edge, or is thinner than a cell).");
  prm.declare_entry("Write VTU", "false", Patterns::Bool(),
                    "Also write the volume mesh with its quality fields as PREFIX_mesh.vtu (PREFIX.msh is always "
                    "written).");
  prm.declare_entry("Binary msh", "false", Patterns::Bool(),
                    "Write PREFIX.msh as binary MSH 4.1: about twice as fast for large meshes, in about as many "
                    "bytes, with every coordinate exact (ASCII keeps 16 digits).");
  prm.leave_subsection();
}

void declare_potential(ParameterHandler& prm) {
  prm.enter_subsection("Potential");
  prm.declare_entry("Kind", "none", Patterns::Selection("none|coulomb|apbs"),
                    "Electrostatic potential the ligand diffuses in: none; coulomb (screened Coulomb, i.e. "
                    "Debye-Hueckel, of the structure's point charges); apbs (linearised Poisson-Boltzmann maps "
                    "from APBS, with the screened Coulomb field of the charges beyond the maps).");
  prm.declare_entry("Ionic strengths", "0", Patterns::List(Patterns::Double(0.0, 10.0), 1),
                    "Ionic strengths of a 1:1 salt, mol/L, comma-separated: one potential and one solve each, "
                    "one row of the rate table each.");
  prm.declare_entry("Temperature", "298.15", Patterns::Double(1.0, 1000.0), "Temperature T, K.");
  prm.declare_entry("Solvent dielectric", "78.54", Patterns::Double(1.0, 1000.0), "Relative permittivity of the solvent.");
  prm.declare_entry("Solute dielectric", "2", Patterns::Double(1.0, 1000.0),
                    "Relative permittivity inside the molecule (APBS only).");
  prm.declare_entry("Ion radius", "2", Patterns::Double(0.0), "Radius of the salt ions, A (APBS ion exclusion).");
  prm.declare_entry("Solvent probe radius", "1.4", Patterns::Double(0.0),
                    "Probe radius of APBS's dielectric boundary (srad), A.");
  prm.declare_entry("APBS executable", "apbs", Patterns::Anything(), "APBS program (APBS 3.x).");
  prm.declare_entry("APBS fine grid spacing", "1.0", Patterns::Double(0.1, 10.0),
                    "Target spacing of APBS's fine (focused) grid, A; its points are rounded up to APBS's "
                    "admissible counts (65, 97, 129, 161, ...).");
  prm.declare_entry("APBS fine grid margin", "10", Patterns::Double(0.0),
                    "The fine grid reaches this far beyond the atoms on every side, A.");
  prm.declare_entry("APBS coarse grid factor", "2", Patterns::Double(1.0, 10.0),
                    "Edge of APBS's coarse grid, in units of the outer sphere radius b (2 spans the sphere), "
                    "which sets the focusing boundary values of the fine grid.");
  prm.leave_subsection();
}

void declare_solver(ParameterHandler& prm) {
  prm.enter_subsection("Solver");
  prm.declare_entry("Diffusion coefficient", "78000", Patterns::Double(0.0),
                    "Relative diffusion coefficient D of the ligand, A^2/us (7.8e4 for acetylcholine).");
  prm.declare_entry("Ligand charge", "1", Patterns::Double(), "Ligand charge z, e; the ligand's energy is W = z phi.");
  prm.declare_entry("Degree", "2", Patterns::Integer(1, 2),
                    "Finite-element degree (FE_SimplexP with a mapping of the same degree; spherical boundaries "
                    "are curved).");
  prm.declare_entry("Outer condition", "bulk", Patterns::Selection("bulk|robin"),
                    "Outer sphere: bulk (p = p_bulk) or robin (the asymptotic condition of an unbounded solvent).");
  prm.declare_entry("Refinements", "0", Patterns::Integer(0, 4),
                    "Uniform refinements of the mesh; the rate is reported at each level (a convergence study).");
  prm.declare_entry("Relative tolerance", "1e-10", Patterns::Double(1e-16, 1e-2),
                    "Conjugate-gradient tolerance relative to the right-hand side.");
  prm.declare_entry("Uncharged reference", "false", Patterns::Bool(),
                    "Also solve without the potential and report each rate's ratio to that one (the "
                    "electrostatic enhancement).");
  prm.leave_subsection();
}

void declare_output(ParameterHandler& prm) {
  prm.enter_subsection("Output");
  prm.declare_entry("Prefix", "molmesh_run", Patterns::Anything(),
                    "Output prefix, relative to the current directory: PREFIX.msh (the solvent mesh), "
                    "PREFIX.json (the summary: rate_constant, dofs and iterations of the first ionic strength, "
                    "rate_table[] with every one), PREFIX_rates.tsv (the rate table), PREFIX_apbs/ (APBS "
                    "inputs, logs and maps).");
  prm.declare_entry("Write fields", "false", Patterns::Bool(),
                    "Write p, u, W and the flux magnitude as PREFIX_I<ionic strength>.vtu.");
  prm.declare_entry("Write images", "true", Patterns::Bool(),
                    "Write PNG reports: PREFIX_surface.png (the molecular surface by chain or residue class, "
                    "reactive patches highlighted), PREFIX_mesh_cut.png (a cut through the volume mesh), "
                    "PREFIX_quality.png (quality histograms before and after improvement) and, with two or more "
                    "ionic strengths, PREFIX_rates.png (the rate constant against ionic strength).");
  prm.leave_subsection();
}

void declare_all(ParameterHandler& prm) {
  declare_structure(prm);
  declare_surface(prm);
  declare_volume_mesh(prm);
  declare_potential(prm);
  declare_solver(prm);
  declare_output(prm);
}

std::vector<std::string> split(const std::string& text, char separator) {
  std::vector<std::string> parts;
  for (const std::string& part : dealii::Utilities::split_string_list(text, separator))
    if (!part.empty()) parts.push_back(part);
  return parts;
}

// deal.II's message for a parameter-file error, without its source-location preamble: the
// "Line N of file F: ..." text that the ParameterHandler writes for the user.
std::string message_of(const dealii::ExceptionBase& error) {
  std::ostringstream text;
  error.print_info(text);
  std::string message = text.str();
  for (char& c : message)
    if (c == '\n') c = ' ';
  while (!message.empty() && message.back() == ' ') message.pop_back();
  const auto start = message.find_first_not_of(' ');
  return start == std::string::npos ? std::string(error.what()) : message.substr(start);
}

// A relative structure path is relative to the parameter file's folder.
std::string resolved_input(const std::string& path, const std::string& prm_path) {
  const std::filesystem::path p(path);
  if (p.is_absolute()) return path;
  return (std::filesystem::path(prm_path).parent_path() / p).lexically_normal().string();
}

RunParameters collect(ParameterHandler& prm, const std::string& prm_path) {
  RunParameters run;
  run.parameter_file = prm_path;
  prm.enter_subsection("Structure");
  for (const std::string& file : split(prm.get("Input files"), ','))
    run.structure.input_files.push_back(resolved_input(file, prm_path));
  run.structure.format = prm.get("Format");
  run.structure.run_pdb2pqr = prm.get_bool("Run pdb2pqr");
  run.structure.pdb2pqr_executable = prm.get("pdb2pqr executable");
  run.structure.pdb2pqr_force_field = prm.get("pdb2pqr force field");
  run.structure.drop_water = prm.get_bool("Drop water");
  run.structure.coarse_grain = prm.get("Coarse grain");
  prm.leave_subsection();

  prm.enter_subsection("Surface");
  run.surface.model = prm.get("Model");
  run.surface.decay = prm.get_double("Decay C");
  run.surface.probe_radius = prm.get_double("Probe radius");
  run.surface.spacing = prm.get_double("Spacing");
  run.surface.flow_steps = int(prm.get_integer("Flow steps"));
  run.surface.drop_cavities = prm.get_bool("Drop cavities");
  run.surface.coarsening_levels = int(prm.get_integer("Coarsening levels"));
  run.surface.coarsening_tolerance = prm.get_double("Coarsening tolerance");
  run.surface.refinement_regions = split(prm.get("Refinement regions"), ';');
  run.surface.min_component_volume = prm.get_double("Min component volume");
  run.surface.threads = int(prm.get_integer("Threads"));
  prm.leave_subsection();

  prm.enter_subsection("Volume mesh");
  run.volume.mesher = prm.get("Mesher");
  run.volume.outer_radius = prm.get_double("Outer radius");
  run.volume.outer_radius_factor = prm.get_double("Outer radius factor");
  run.volume.outer_edge_length = prm.get_double("Outer edge length");
  run.volume.active_sites = split(prm.get("Active sites"), ';');
  run.volume.max_radius_edge_ratio = prm.get_double("Max radius edge ratio");
  run.volume.min_dihedral_deg = prm.get_double("Min dihedral");
  run.volume.surface_size_factor = prm.get_double("Surface size factor");
  run.volume.active_site_size_factor = prm.get_double("Active site size factor");
  run.volume.max_volume = prm.get_double("Max volume");
  run.volume.smoothing_sweeps = int(prm.get_integer("Smooth iterations"));
  run.volume.contract_fraction = prm.get_double("Contract worst");
  run.volume.final_sweeps = int(prm.get_integer("Final smooth iterations"));
  run.volume.exact_surface = prm.get_bool("Exact surface");
  run.volume.write_vtu = prm.get_bool("Write VTU");
  run.volume.binary_msh = prm.get_bool("Binary msh");
  prm.leave_subsection();

  prm.enter_subsection("Potential");
  run.potential.kind = prm.get("Kind");
  run.potential.ionic_strengths_M.clear();
  for (const std::string& value : split(prm.get("Ionic strengths"), ','))
    run.potential.ionic_strengths_M.push_back(dealii::Utilities::string_to_double(value));
  run.potential.temperature_K = prm.get_double("Temperature");
  run.potential.solvent_dielectric = prm.get_double("Solvent dielectric");
  run.potential.solute_dielectric = prm.get_double("Solute dielectric");
  run.potential.ion_radius_A = prm.get_double("Ion radius");
  run.potential.probe_radius_A = prm.get_double("Solvent probe radius");
  run.potential.apbs_executable = prm.get("APBS executable");
  run.potential.fine_spacing_A = prm.get_double("APBS fine grid spacing");
  run.potential.fine_margin_A = prm.get_double("APBS fine grid margin");
  run.potential.coarse_length_factor = prm.get_double("APBS coarse grid factor");
  prm.leave_subsection();

  prm.enter_subsection("Solver");
  run.solver.diffusion_A2_per_us = prm.get_double("Diffusion coefficient");
  run.solver.ligand_charge = prm.get_double("Ligand charge");
  run.solver.degree = unsigned(prm.get_integer("Degree"));
  run.solver.outer_condition = prm.get("Outer condition");
  run.solver.refinements = unsigned(prm.get_integer("Refinements"));
  run.solver.relative_tolerance = prm.get_double("Relative tolerance");
  run.solver.uncharged_reference = prm.get_bool("Uncharged reference");
  prm.leave_subsection();

  prm.enter_subsection("Output");
  run.output.prefix = prm.get("Prefix");
  run.output.write_fields = prm.get_bool("Write fields");
  run.output.write_images = prm.get_bool("Write images");
  prm.leave_subsection();
  return run;
}

// Sets "A/B/Entry" to `value`, entering the sections on the way.
void apply_override(ParameterHandler& prm, const ParameterOverride& setting) {
  const std::vector<std::string> path = dealii::Utilities::split_string_list(setting.first, '/');
  for (std::size_t i = 0; i + 1 < path.size(); ++i) prm.enter_subsection(path[i]);
  try {
    prm.set(path.back(), setting.second);
  } catch (const dealii::ExceptionBase& error) {
    throw InputError("--set " + setting.first + "=" + setting.second + ": " + message_of(error) +
                     " (run molmesh run --print-parameters for every section and entry)");
  }
  for (std::size_t i = 0; i + 1 < path.size(); ++i) prm.leave_subsection();
}

void check_consistency(const RunParameters& run) {
  if (run.structure.input_files.empty())
    throw InputError(run.parameter_file + ": Structure/Input files names no file");
  try {
    parse_coarse_grain_level(run.structure.coarse_grain);
  } catch (const InputError& error) {
    throw InputError(run.parameter_file + ": Structure/Coarse grain: " + error.what());
  }
  if (run.volume.active_sites.empty())
    throw InputError(run.parameter_file + ": Volume mesh/Active sites is empty; give at least one reactive patch (e.g. all)");
  if (run.surface.model == "gaussian" && run.surface.decay == 0.0 && !(run.surface.probe_radius > 0.0))
    throw InputError(run.parameter_file + ": Surface/Decay C is 0 and Probe radius is 0; give C < 0 or a probe radius "
                     "to choose it for");
  if (run.potential.kind == "none" && run.potential.ionic_strengths_M.size() > 1)
    throw InputError(run.parameter_file + ": several Potential/Ionic strengths without a potential (Kind = none) would "
                     "give the same rate; use Kind = coulomb or apbs, or one ionic strength");
}

}  // namespace

ParameterOverride parse_parameter_override(const std::string& text) {
  const auto equals = text.find('=');
  const auto slash = text.find('/');
  if (equals == std::string::npos || slash == std::string::npos || slash > equals || equals == 0)
    throw InputError("--set '" + text + "': write SECTION/ENTRY=VALUE, e.g. --set \"Potential/Ionic strengths=0.15\"");
  return {text.substr(0, equals), text.substr(equals + 1)};
}

namespace {

constexpr const char* print_parameters_hint =
    " (run molmesh run --print-parameters for every section and entry with its pattern)";

std::string read_parameter_file(const std::string& prm_path) {
  std::ifstream file(prm_path, std::ios::binary);
  if (!file || std::filesystem::is_directory(prm_path))
    throw InputError("cannot open parameter file " + prm_path + " (check the path)");
  std::ostringstream text;
  text << file.rdbuf();
  return text.str();
}

// deal.II checks a value against its pattern only up to a NUL byte but converts all of it, so a
// NUL would pass the check and fail later; no text file holds one.
void reject_nul_bytes(const std::string& text, const std::string& prm_path) {
  const std::size_t nul = text.find('\0');
  if (nul == std::string::npos) return;
  const long line = 1 + long(std::count(text.begin(), text.begin() + std::ptrdiff_t(nul), '\n'));
  throw line_error(prm_path, line, "holds a NUL byte; parameter files are plain text (is this a binary file?)");
}

InputError parameter_file_error(const std::string& prm_path, const dealii::ExceptionBase& error) {
  const std::string message = message_of(error);
  return InputError((message.find(prm_path) == std::string::npos ? prm_path + ": " : std::string()) + message +
                    print_parameters_hint);
}

}  // namespace

RunParameters read_run_parameters(const std::string& prm_path, const std::vector<ParameterOverride>& overrides) {
  ParameterHandler prm;
  declare_all(prm);
  const std::string text = read_parameter_file(prm_path);
  reject_nul_bytes(text, prm_path);
  std::istringstream input(text);
  try {
    prm.parse_input(input, prm_path);
  } catch (const dealii::ExceptionBase& error) {
    throw parameter_file_error(prm_path, error);
  }
  for (const ParameterOverride& setting : overrides) apply_override(prm, setting);
  // The patterns have accepted every value; a conversion that still fails (an included file, a
  // pattern laxer than its conversion) is reported against the file all the same.
  RunParameters run;
  try {
    run = collect(prm, prm_path);
  } catch (const dealii::ExceptionBase& error) {
    throw parameter_file_error(prm_path, error);
  }
  check_consistency(run);
  return run;
}

std::string annotated_default_parameters() {
  ParameterHandler prm;
  declare_all(prm);
  std::ostringstream text;
  text << "# molmesh run parameter file: every entry with its default. Lengths in A, time in us,\n"
          "# diffusion coefficients in A^2/us, potentials in kT/e, temperatures in K, ionic strengths in mol/L.\n"
          "# Run it with: molmesh run FILE.prm\n\n";
  prm.print_parameters(text, ParameterHandler::OutputStyle(ParameterHandler::PRM | ParameterHandler::KeepDeclarationOrder));
  return text.str();
}

}  // namespace molmesh

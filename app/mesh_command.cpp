// molmesh mesh INPUT -o PREFIX: the molecular surface and the tetrahedral mesh of the solvent
// between it and an outer sphere S0 (and of the molecule inside it), with boundary and region
// ids, in Gmsh .msh 4.1, VTU and optionally TetGen files, and a JSON summary.
//
// Defaults. S0 is centred at the atoms' geometric centre with radius 3 r (r the largest
// distance from the centre to a surface vertex, the circumradius of paper section 4.2.1) and
// edges of max(0.2 R, 2 H) for radius R and grid spacing H: the bulk condition needs no detail
// there, and the sizing field grades the elements from the molecular surface out to that size.
// Then the volume quality improvement of paper section 5 (eq. 23 relocation of interior
// vertices, contraction of the worst elements' edges; boundaries untouched), and, when asked
// for, the radial extension from S0 to S1 (section 4.2.1, eq. 17), after the improvement so
// S0's vertices stay on S0 and the extension's prisms stay as built.

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>

#include "commands.hpp"
#include "json_output.hpp"
#include "report_images.hpp"
#include "resource_usage.hpp"
#include "mesher/core/atomic_file.hpp"
#include "mesher/core/error.hpp"
#include "mesher/tetmesh/tet_mesh_io.hpp"
#include "stopwatch.hpp"
#include "structure_options.hpp"
#include "surface_pipeline.hpp"
#include "tet_mesh_report.hpp"
#include "volume_pipeline.hpp"

namespace molmesh::cli {

namespace {

struct MeshArguments {
  StructureInput input;
  SurfaceOptions surface;
  OutputTarget output;
  std::string volume_mesher = "tetgen";
  std::vector<std::string> active_sites;
  bool no_interior = false;
  VolumeOptions volume;  // its sites, mesh_interior and threads come from the options above
  std::vector<std::string> formats{"msh", "vtu"};
  bool msh_binary = false;
  bool images = false;  // --png
  std::string memory = "auto";  // --memory: auto, fast or low (MemoryUse)
};

// Fails before any work when the output directory is missing, as writing would at the end.
void check_output_directory(const std::string& prefix) {
  const std::filesystem::path directory = std::filesystem::path(prefix).parent_path();
  if (!directory.empty() && !std::filesystem::is_directory(directory))
    throw InputError("cannot create output file " + prefix + ".msh: no directory " + directory.string() +
                     " (check that the directory exists and is writable)");
}

// Writes TetGen's files if asked for, then moves the `staged` files (written while the mesh was
// checked) into place. On failure removes what this run wrote, so a failed run leaves no files.
// Returns the files written.
std::vector<std::string> write_outputs(bool tetgen, const std::string& prefix, const TetMesh& mesh,
                                       const std::vector<StagedFile*>& staged) {
  std::vector<std::string> written;
  try {
    if (tetgen) {
      written = {prefix + ".node", prefix + ".ele", prefix + ".face"};  // a failure may leave any of them
      write_tetgen_files(prefix, mesh);
    }
    for (StagedFile* file : staged) {
      file->commit();
      written.push_back(file->path());
    }
  } catch (...) {
    for (const std::string& path : written) std::remove(path.c_str());
    throw;
  }
  return written;
}

void run(const MeshArguments& args) {
  std::vector<ActiveSiteSpec> sites;
  for (const auto& spec : args.active_sites) sites.push_back(parse_active_site(spec));
  check_output_directory(args.output.prefix);
  const bool writes_msh = std::find(args.formats.begin(), args.formats.end(), "msh") != args.formats.end();
  if (args.msh_binary && !writes_msh)
    throw InputError("--msh-binary applies to PREFIX.msh, which --formats leaves out; add msh to --formats or drop "
                     "--msh-binary");

  Stopwatch whole, clock;
  const Molecule molecule = args.input.read();
  const double read_seconds = clock.lap();
  VolumeOptions options = args.volume;
  options.memory = args.memory == "low" ? MemoryUse::low : args.memory == "fast" ? MemoryUse::fast : MemoryUse::automatic;
  options.sites = sites;
  options.mesh_interior = !args.no_interior;
  options.threads = args.surface.model.threads;
  // Gmsh writes on one thread, so the .msh is written beside the final mesh's checks and
  // qualities, and the .vtu as soon as the qualities are known; both are moved into place once
  // the run has succeeded.
  auto asked_for = [&args](const char* format) {
    return std::find(args.formats.begin(), args.formats.end(), format) != args.formats.end();
  };
  std::optional<StagedFile> staged_msh, staged_vtu;
  double msh_seconds = 0.0, vtu_seconds = 0.0;
  if (asked_for("msh")) {
    staged_msh.emplace(args.output.prefix + ".msh");
    const MshEncoding encoding = args.msh_binary ? MshEncoding::binary : MshEncoding::ascii;
    // Beside the checks from the mesh in memory, or after them with its tetrahedra on disk
    // (MemoryUse::low).
    auto write_msh = [&staged_msh, &msh_seconds](const std::function<void(const std::string&)>& write) {
      Stopwatch writing;
      staged_msh->write(write);
      msh_seconds = writing.lap();
    };
    options.while_checking = [write_msh, encoding](const TetMesh& mesh) {
      write_msh([&](const std::string& temporary) { write_tet_msh(temporary, mesh, encoding); });
    };
    options.after_checks = [write_msh, encoding](TetMesh& mesh) {
      write_msh([&](const std::string& temporary) { write_tet_msh_spilling(temporary, mesh, encoding); });
    };
  }
  if (asked_for("vtu")) {
    staged_vtu.emplace(args.output.prefix + ".vtu");
    options.with_qualities = [&staged_vtu, &vtu_seconds](const TetMesh& mesh, const std::vector<TetQualityFields>& qualities) {
      Stopwatch writing;
      staged_vtu->write([&](const std::string& temporary) { write_tet_vtu(temporary, mesh, qualities); });
      vtu_seconds = writing.lap();
    };
  }
  std::vector<StagedFile*> staged;
  for (std::optional<StagedFile>* file : {&staged_msh, &staged_vtu})
    if (*file) staged.push_back(&**file);
  SurfaceResult surface;
  VolumeResult volume;
  if (args.volume_mesher == "paper") {
    volume = build_octree_mesh(molecule, args.surface, options, surface);
  } else {
    surface = build_molecular_surface(molecule, args.surface);
    clock.lap();
    volume = build_volume_mesh(molecule, surface, args.surface.spacing, options);
  }
  nlohmann::json timings = surface.timings;
  timings["read"] = read_seconds;
  timings.update(volume.timings);
  clock.lap();

  std::vector<std::string> written = write_outputs(asked_for("tetgen"), args.output.prefix, volume.mesh, staged);
  if (args.images) {
    try {
      for (const std::string& image : write_mesh_images(args.output.prefix, molecule, surface, volume))
        written.push_back(image);
    } catch (...) {
      for (const auto& path : written) std::remove(path.c_str());
      throw;
    }
  }
  timings["write"] = clock.lap();
  if (staged_msh) timings[volume.memory == MemoryUse::low ? "write_msh_after_quality" : "write_msh_beside_quality"] = msh_seconds;
  if (staged_vtu) timings["write_vtu_beside_quality"] = vtu_seconds;

  const nlohmann::json summary = {
      {"molecule", describe_molecule(molecule)},
      {"model", surface.model_report},
      {"parameters",
       {{"spacing_A", args.surface.spacing},
        {"threads", args.surface.model.threads},
        {"flow_steps", args.surface.flow.steps},
        {"volume_mesher", args.volume_mesher},
        {"outer_radius_A", volume.outer_radius},
        {"smooth_iterations", args.volume.improvement.smoothing_sweeps},
        {"contract_worst", args.volume.improvement.contract_fraction},
        {"optimize_below_dihedral_deg", args.volume.improvement.optimize_below_dihedral_deg},
        {"improvement_blocks", args.volume.improvement_blocks},
        {"memory", args.memory},
        {"exact_surface", args.volume.exact_surface},
        {"msh_encoding", args.msh_binary ? "binary" : "ascii"},
        {"extension_radius_A", volume.extension_radius},
        {"extension_layers", volume.volume["extension"].value("layers", 0)},
        {"interior", !args.no_interior},
        {"max_radius_edge_ratio", args.volume.tetgen.max_radius_edge_ratio},
        {"min_dihedral_bound_deg", args.volume.tetgen.min_dihedral_deg},
        {"surface_size_factor", args.volume.tetgen.surface_size_factor},
        {"active_site_size_factor", args.volume.tetgen.active_site_size_factor},
        {"max_volume_A3", args.volume.tetgen.max_volume},
        {"active_sites", args.active_sites}}},
      {"surface", surface_section(surface)},
      {"component_filter", surface.component_filter},
      {"volume", volume.volume},
      {"active_sites", volume.sites},
      {"files", written},
      {"timings_s", timings},
      {"resources", resources_json(whole.lap())}};
  try {
    write_json(args.output.summary_path(), summary);
  } catch (...) {
    for (const auto& path : written) std::remove(path.c_str());
    throw;
  }
  std::printf("surface: %zu vertices, %zu triangles, %zu components; outer sphere radius %.1f Å (%zu triangles)\n",
              surface.mesh.vertices.size(), surface.mesh.triangles.size(), surface.topology.components,
              volume.outer_radius, volume.outer_triangles);
  print_volume_stages(volume.volume);
  print_volume_summary(volume.volume);
  print_resources(double(summary["resources"]["wall_s"]));
}

}  // namespace

void register_mesh_command(CLI::App& app) {
  auto args = std::make_shared<MeshArguments>();
  auto* command = app.add_subcommand("mesh", "Mesh the molecular surface and the solvent (and molecule) volume");
  add_structure_options(*command, args->input);
  add_surface_options(command, args->surface);
  add_output_options(*command, args->output, "PREFIX.msh, PREFIX.vtu, PREFIX.json (and --formats)");
  command->add_option("--volume-mesher", args->volume_mesher,
                      "Volume mesher: tetgen (constrained Delaunay from the contoured surface) or paper (the octree primal "
                      "extraction of paper section 4.2.2, surface and volume from one octree)")
      ->capture_default_str()
      ->check(CLI::IsMember({"paper", "tetgen"}));
  auto* radius = command->add_option("--outer-radius", args->volume.outer_radius, "Radius of the outer sphere S0, Å")
                     ->check(CLI::PositiveNumber);
  command->add_option("--outer-radius-factor", args->volume.outer_radius_factor,
                      "Radius of S0 as a multiple of the molecule's circumradius about its centre")
      ->capture_default_str()
      ->check(CLI::Range(1.01, 1000.0))
      ->excludes(radius);
  command->add_option("--outer-edge-length", args->volume.outer_edge,
                      "Edge length of S0's triangles, Å (0: max(0.2 radius, 2 spacing))")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  command->add_option("--active-site", args->active_sites,
                      "Reactive patch, boundary id 10+i (repeatable): all | sphere:x,y,z,r | residues:[CHAIN:]N1,N2,...");
  command->add_flag("--no-interior", args->no_interior, "Mesh the solvent only (the molecule is left as a hole)");
  command->add_option("--max-radius-edge", args->volume.tetgen.max_radius_edge_ratio,
                      "TetGen quality bound on circumradius / shortest edge")
      ->capture_default_str()
      ->check(CLI::Range(1.05, 100.0));
  command->add_option("--min-dihedral", args->volume.tetgen.min_dihedral_deg, "TetGen quality bound on dihedral angles, degrees")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 30.0));
  command->add_option("--surface-size-factor", args->volume.tetgen.surface_size_factor,
                      "Target element size at the molecular surface, in units of its local edge length")
      ->capture_default_str()
      ->check(CLI::Range(0.1, 100.0));
  command->add_option("--active-site-size-factor", args->volume.tetgen.active_site_size_factor,
                      "The same on active sites (finer there, where the reactive flux is computed)")
      ->capture_default_str()
      ->check(CLI::Range(0.1, 100.0));
  command->add_option("--max-volume", args->volume.tetgen.max_volume, "Upper bound on TetGen's tetrahedra's volume, Å³ (0: none); S0's triangles and the sizes shrink to "
                      "allow it, and the improvement may exceed it by a few percent. TetGen path only")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  command->add_option("--smooth-iterations", args->volume.improvement.smoothing_sweeps,
                      "Sweeps relocating interior vertices to the mass centre of their star (paper eq. 23) before "
                      "edge contraction; 0 with --contract-worst 0 skips the improvement")
      ->capture_default_str()
      ->check(CLI::Range(0, 1000));
  command->add_option("--contract-worst", args->volume.improvement.contract_fraction,
                      "Fraction of worst tetrahedra (by Joe-Liu and by dihedral angle) whose interior edges are "
                      "contracted where that improves them")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  command->add_option("--optimize-below-dihedral", args->volume.improvement.optimize_below_dihedral_deg,
                      "Free corners of tetrahedra with a dihedral angle below this (degrees) are moved by a local "
                      "search that raises their star's worst element, after the contraction and flips (0: none)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 60.0));
  command->add_option("--improvement-blocks", args->volume.improvement_blocks,
                      "Improve the mesh as this many slabs at once, each with its cuts fixed, then around the cuts "
                      "(subvolume decomposition; the result does not depend on --threads); 0: the two regions at once")
      ->capture_default_str()
      ->check(CLI::Range(0, 256));
  command->add_option("--memory", args->memory,
                      "How much the run holds at once: fast (the .msh written beside the final checks, the mesh and "
                      "Gmsh's copy of it in memory together), low (the first improvement in 8 blocks, two at a time, and "
                      "the .msh written after the checks with the tetrahedra on disk: about a fifth less peak memory "
                      "for about a fifth more time), or auto (fast unless only low would fit)")
      ->capture_default_str()
      ->check(CLI::IsMember({"auto", "fast", "low"}));
  command->add_flag("--exact-surface", args->volume.exact_surface,
                    "Keep every surface vertex on the flowed surface: none steps off it to lift a tetrahedron above "
                    "10 degrees where the surface is thinner than a cell (paper path) or folds over a short edge "
                    "(TetGen path)");
  command->add_option("--final-smooth-iterations", args->volume.improvement.final_sweeps,
                      "Relocation sweeps after the contraction")
      ->capture_default_str()
      ->check(CLI::Range(0, 1000));
  auto* extension_radius = command->add_option("--extension-radius", args->volume.extension_radius,
                                               "Radius r1 of the sphere S1 the mesh is extended to from S0, Å (paper "
                                               "section 4.2.1; default: no extension)")
                               ->check(CLI::PositiveNumber);
  command->add_option("--extension-factor", args->volume.extension_factor,
                      "r1 as a multiple of the molecule's circumradius (the paper uses 20-40; 0: no extension)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 10000.0))
      ->excludes(extension_radius);
  command->add_option("--extension-layers", args->volume.extension_layers,
                      "Layers from S0 to S1, step k of length k h (eq. 17); 0: the count for which no layer's prisms are much taller or flatter than wide")
      ->capture_default_str()
      ->check(CLI::Range(0, 100000));
  command->add_option("--formats", args->formats, "Files to write: msh, vtu, tetgen (.node/.ele/.face)")
      ->capture_default_str()
      ->check(CLI::IsMember({"msh", "vtu", "tetgen"}));
  command->add_flag("--msh-binary", args->msh_binary,
                    "Write PREFIX.msh as binary MSH 4.1: about twice as fast for large meshes, in about as many bytes, "
                    "with every coordinate exact; Gmsh, meshio and molmesh solve/quality read it");
  command->add_flag("--png", args->images,
                    "Also write PNG reports: PREFIX_surface.png (by chain or residue class, active sites "
                    "highlighted), PREFIX_mesh_cut.png and PREFIX_quality.png (histograms, paper Fig. 13)");
  command->callback([args] { run(*args); });
}

}  // namespace molmesh::cli

// molmesh bench: throughput of each pipeline stage on real structures, printed as a table.
// Figures are rates measured in one run (best of --repeat), so they compare across thread
// counts even on a busy machine.


#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <memory>

#include "commands.hpp"
#include "json_output.hpp"
#include "mesher/molecule/coarse_grain.hpp"
#include "mesher/molecule/read_structure.hpp"
#include "mesher/surface/dual_contouring.hpp"
#include "mesher/surface/surface_flow.hpp"
#include "mesher/volume/gaussian_density.hpp"
#include "mesher/volume/narrow_band_grid.hpp"
#include "resource_usage.hpp"
#include "stopwatch.hpp"
#include "surface_pipeline.hpp"
#include "volume_pipeline.hpp"

namespace molmesh::cli {

namespace {

struct BenchArguments {
  std::vector<std::string> inputs{"/usr/share/apbs/examples/misc/mache.pqr"};
  std::vector<int> threads{1, 2};
  double spacing = 0.5;
  double decay = -0.26;
  std::vector<double> surface_spacings{1.0, 0.5};
  double volume_spacing = 1.0;  // 0: no volume benchmark
  int repeat = 3;
  std::string json_path;
  int copies = 1;                      // synthetic assembly of this many copies of each input
  std::string coarse_grain = "atoms";  // atoms | residues | residues:N
  int coarsening_levels = 0;           // adaptive surface of the whole-mesh benchmark
  double coarsening_tolerance = 0.2;
  std::vector<std::string> volume_meshers{"tetgen", "paper"};  // of the whole-mesh benchmark
};

// `copies` copies of `molecule` on a cubic lattice, 4 Å apart at their bounding boxes, each copy's
// chains renamed with the copy number: a compact assembly of separate parts, like a ribosome's
// subunits, for sizes beyond the structures at hand.
Molecule assembly_of_copies(const Molecule& molecule, int copies) {
  if (copies <= 1) return molecule;
  Eigen::Vector3d lower = Eigen::Vector3d::Constant(INFINITY), upper = -lower;
  for (const Atom& atom : molecule.atoms) {
    lower = lower.cwiseMin(atom.position - Eigen::Vector3d::Constant(atom.radius));
    upper = upper.cwiseMax(atom.position + Eigen::Vector3d::Constant(atom.radius));
  }
  const Eigen::Vector3d pitch = (upper - lower).array() + 4.0;
  const int side = int(std::ceil(std::cbrt(double(copies)) - 1e-9));
  Molecule assembly;
  assembly.source = molecule.source + " x" + std::to_string(copies);
  assembly.has_charges = molecule.has_charges;
  assembly.radii_source = molecule.radii_source;
  for (int c = 0; c < copies; ++c) {
    const Eigen::Vector3d shift(double(c % side) * pitch.x(), double((c / side) % side) * pitch.y(),
                                double(c / (side * side)) * pitch.z());
    for (Atom atom : molecule.atoms) {
      atom.position += shift;
      atom.chain += std::to_string(c + 1);
      assembly.atoms.push_back(atom);
    }
  }
  return assembly;
}

// The benchmark's structure: the file, as an assembly of copies and coarse-grained as asked.
Molecule bench_structure(const std::string& input, const BenchArguments& args) {
  const int residues_per_bead = parse_coarse_grain_level(args.coarse_grain);
  const Molecule assembly = assembly_of_copies(read_structure(input), args.copies);
  return residues_per_bead == 0 ? assembly : residue_beads(assembly, residues_per_bead);
}

// (atom, grid point) pairs inside the cutoff: each atom's cutoff ball holds about
// (4/3) pi r_c^3 / h^3 samples, and the grid covers every ball whole.
double atom_point_contributions(const GaussianDensity& density, double spacing) {
  double total = 0.0;
  for (std::size_t s = 0; s < density.modelled_atom_count(); ++s)
    total += 4.0 / 3.0 * M_PI * std::pow(density.cutoff_radius(s) / spacing, 3);
  return total;
}

double best_seconds(int repeat, const std::function<void()>& work) {
  double best = INFINITY;
  for (int r = 0; r < repeat; ++r) {
    Stopwatch clock;
    work();
    best = std::min(best, clock.lap());
  }
  return best;
}

// The whole mesh of `molmesh mesh` (surface with flow, both regions, improvement) once per
// thread count: the stages are too long to repeat, and TetGen and the improvement are serial.
nlohmann::json volume_benchmark(const BenchArguments& args) {
  nlohmann::json rows = nlohmann::json::array();
  std::printf("\nWhole mesh (surface and flow, both regions by TetGen or by the octree, improvement, checks), C = %g, H = %g Å, "
              "%d coarsening level(s) at %g Å, %s, %d cop%s, one run each\n",
              args.decay, args.volume_spacing, args.coarsening_levels, args.coarsening_tolerance,
              args.coarse_grain.c_str(), args.copies, args.copies == 1 ? "y" : "ies");
  std::printf("%-28s %7s %7s %7s %10s %9s %9s %9s %9s %12s %10s\n", "structure", "atoms", "mesher", "threads",
              "tetrahedra", "surface s", "mesher s", "improve s", "total s", "ktets/s", "katoms/s");
  for (const auto& input : args.inputs) {
    const Molecule molecule = bench_structure(input, args);
    for (const std::string& mesher : args.volume_meshers)
    for (int threads : args.threads) {
      SurfaceOptions surface_options;
      surface_options.coarsening_levels = args.coarsening_levels;
      surface_options.coarsening_tolerance = args.coarsening_tolerance;
      surface_options.model.decay = args.decay;
      surface_options.model.threads = threads;
      surface_options.flow.threads = threads;
      surface_options.spacing = args.volume_spacing;
      VolumeOptions volume_options;
      volume_options.threads = threads;
      Stopwatch clock;
      SurfaceResult surface;
      VolumeResult volume;
      double surface_seconds = 0.0, volume_seconds = 0.0, meshing = 0.0;
      if (mesher == "paper") {
        surface_options.coarsening_levels = 0;  // the octree contours at the finest level
        volume = build_octree_mesh(molecule, surface_options, volume_options, surface);
        const double total_seconds = clock.lap();
        surface_seconds = surface_stage_seconds(surface);
        volume_seconds = total_seconds - surface_seconds;
        meshing = volume.timings.value("octree_mesh", 0.0) + volume.timings.value("place_surfaces", 0.0);
      } else {
        surface = build_molecular_surface(molecule, surface_options);
        surface_seconds = clock.lap();
        volume = build_volume_mesh(molecule, surface, args.volume_spacing, volume_options);
        volume_seconds = clock.lap();
        meshing = volume.timings.value("tetgen", 0.0);
      }
      const double total = surface_seconds + volume_seconds;
      // Both paths improve, then remesh cavities at poor surface tetrahedra and give way; the paper
      // path also places the surface again (by moves, then in remeshed cavities) and improves again.
      double improve = 0.0;
      for (const char* stage : {"improve", "place_surfaces_again", "remesh_cavities", "improve_again", "give_way"})
        improve += volume.timings.value(stage, 0.0);
      std::printf("%-28s %7zu %7s %7d %10zu %9.2f %9.2f %9.2f %9.2f %12.1f %10.2f\n",
                  std::filesystem::path(input).filename().c_str(), molecule.atoms.size(), mesher.c_str(), threads,
                  volume.mesh.tets.size(), surface_seconds, meshing, improve, total,
                  double(volume.mesh.tets.size()) / total / 1e3, double(molecule.atoms.size()) / total / 1e3);
      rows.push_back({{"structure", input}, {"atoms", molecule.atoms.size()}, {"volume_mesher", mesher}, {"threads", threads},
                      {"spacing_A", args.volume_spacing}, {"tetrahedra", volume.mesh.tets.size()},
                      {"vertices", volume.mesh.vertices.size()}, {"surface_s", surface_seconds},
                      {"volume_s", volume_seconds}, {"volume_stages_s", volume.timings}, {"total_s", total},
                      {"min_dihedral_deg", volume.volume["quality"]["min_dihedral_deg"]}});
    }
  }
  std::printf("peak memory of the whole benchmark: %.2f GB\n", peak_memory_bytes() / 1e9);
  return rows;
}

void run(const BenchArguments& args) {
  nlohmann::json results = nlohmann::json::array();
  std::printf("Gaussian density on a grid, C = %g, spacing %g Å (best of %d)\n", args.decay,
              args.spacing, args.repeat);
  std::printf("(band: the narrow band the paper path samples, its time and its bytes against the dense grid's)\n");
  std::printf("%-28s %7s %9s %7s %9s %12s %14s %8s %9s %11s\n", "structure", "atoms", "grid pts", "threads",
              "seconds", "Mpoints/s", "Gcontrib/s", "speedup", "band s", "band bytes");
  for (const auto& input : args.inputs) {
    const Molecule molecule = bench_structure(input, args);
    const GaussianDensity density = GaussianDensity::with_decay(molecule, args.decay);
    const GridSpec grid = grid_covering(density.bounding_box(), args.spacing, 0.0);
    const double contributions = atom_point_contributions(density, args.spacing);
    double serial = 0.0;
    for (int threads : args.threads) {
      const double seconds =
          best_seconds(args.repeat, [&] { (void)density.sample(grid, threads); });
      std::size_t band_bytes = 0;
      const double band_seconds =
          best_seconds(args.repeat, [&] { band_bytes = sample_narrow_band(density, grid, threads).bytes(); });
      const double band_fraction = double(band_bytes) / (double(grid.size()) * sizeof(double));
      if (serial == 0.0) serial = seconds;
      const double points_rate = double(grid.size()) / seconds;
      const double contribution_rate = contributions / seconds;
      std::printf("%-28s %7zu %9zu %7d %9.3f %12.1f %14.3f %8.2f %9.3f %10.1f%%\n",
                  std::filesystem::path(input).filename().c_str(), molecule.atoms.size(), grid.size(),
                  threads, seconds, points_rate / 1e6, contribution_rate / 1e9, serial / seconds, band_seconds,
                  100.0 * band_fraction);
      results.push_back({{"structure", input}, {"atoms", molecule.atoms.size()},
                         {"grid_points", grid.size()}, {"threads", threads},
                         {"seconds", seconds}, {"grid_points_per_s", points_rate},
                         {"atom_point_contributions_per_s", contribution_rate},
                         {"narrow_band_seconds", band_seconds}, {"narrow_band_bytes_per_dense_byte", band_fraction},
                         {"cutoff_radius_A", density.max_cutoff_radius()}});
    }
  }
  nlohmann::json surfaces = nlohmann::json::array();
  std::printf("\nSurface by dual contouring (sampling, crossings, QEF, projection), C = %g, then the quality flow "
              "(%d steps, with projection)\n", args.decay, SurfaceFlowOptions{}.steps);
  std::printf("%-28s %8s %7s %9s %7s %9s %12s %8s %9s\n", "structure", "H/Å", "atoms", "vertices", "threads",
              "seconds", "kvertices/s", "speedup", "flow s");
  for (const auto& input : args.inputs) {
    const Molecule molecule = bench_structure(input, args);
    const GaussianDensity density = GaussianDensity::with_decay(molecule, args.decay);
    for (double spacing : args.surface_spacings) {
      const GridSpec grid = grid_covering(density.bounding_box(), spacing, 2.0 * spacing);
      double serial = 0.0;
      for (int threads : args.threads) {
        DualContouringOptions options;
        options.threads = threads;
        TriangleMesh mesh;
        const double seconds = best_seconds(args.repeat, [&] { mesh = dual_contour(density, grid, options); });
        const std::size_t vertices = mesh.vertices.size();
        if (serial == 0.0) serial = seconds;
        // The flow is serial but for its model evaluations, so it is timed once per spacing, on the
        // first thread count.
        double flow_seconds = NAN;
        if (threads == args.threads.front())
          flow_seconds = best_seconds(args.repeat, [&] {
            TriangleMesh flowed = mesh;
            SurfaceFlowOptions flow;
            flow.threads = threads;
            (void)improve_surface(flowed, flow, &density);
          });
        char flow_column[32] = "-";
        if (std::isfinite(flow_seconds)) std::snprintf(flow_column, sizeof flow_column, "%.3f", flow_seconds);
        std::printf("%-28s %8.2f %7zu %9zu %7d %9.3f %12.1f %8.2f %9s\n",
                    std::filesystem::path(input).filename().c_str(), spacing, molecule.atoms.size(), vertices, threads,
                    seconds, double(vertices) / seconds / 1e3, serial / seconds, flow_column);
        nlohmann::json row = {{"structure", input}, {"spacing_A", spacing}, {"vertices", vertices},
                              {"threads", threads}, {"seconds", seconds},
                              {"vertices_per_s", double(vertices) / seconds}};
        if (std::isfinite(flow_seconds)) row["flow_seconds"] = flow_seconds;
        surfaces.push_back(row);
      }
    }
  }
  const nlohmann::json volumes = args.volume_spacing > 0.0 ? volume_benchmark(args) : nlohmann::json::array();
  if (!args.json_path.empty())
    write_json(args.json_path, {{"grid_sampling", results}, {"surface", surfaces}, {"volume", volumes},
                                {"parameters", {{"C", args.decay}, {"spacing_A", args.spacing}}}});
}

}  // namespace

void register_bench_command(CLI::App& app) {
  auto args = std::make_shared<BenchArguments>();
  auto* command = app.add_subcommand("bench", "Print the throughput of each stage on real structures");
  command->add_option("INPUTS", args->inputs, "Structure files to time")->capture_default_str();
  command->add_option("--threads", args->threads, "Thread counts to compare")
      ->capture_default_str()
      ->check(CLI::Range(1, 1024));
  command->add_option("--spacing", args->spacing, "Grid spacing in Å")->capture_default_str()->check(CLI::PositiveNumber);
  command->add_option("--C", args->decay, "Gaussian decay constant")->capture_default_str();
  command->add_option("--surface-spacings", args->surface_spacings, "Grid spacings of the surface benchmark, Å")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  command->add_option("--volume-spacing", args->volume_spacing,
                      "Grid spacing of the whole-mesh benchmark, Å (0: skip it)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  command->add_option("--repeat", args->repeat, "Runs per figure; the best is reported")
      ->capture_default_str()
      ->check(CLI::Range(1, 100));
  command->add_option("--json", args->json_path, "Also write the figures to this JSON file");
  command->add_option("--copies", args->copies,
                      "Benchmark a synthetic assembly of this many copies of each input")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  command->add_option("--coarse-grain", args->coarse_grain, "Benchmark beads: atoms, residues or residues:N")
      ->capture_default_str();
  command->add_option("--coarsen-levels", args->coarsening_levels, "Adaptive surface of the whole-mesh benchmark")
      ->capture_default_str()
      ->check(CLI::Range(0, max_coarsening_levels));
  command->add_option("--coarsen-tolerance", args->coarsening_tolerance, "Its tolerance, Å")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  command->add_option("--volume-meshers", args->volume_meshers,
                      "Volume meshers of the whole-mesh benchmark (the paper's uses no --coarsen-levels)")
      ->capture_default_str()
      ->check(CLI::IsMember({"tetgen", "paper"}));
  command->callback([args] { run(*args); });
}

}  // namespace molmesh::cli

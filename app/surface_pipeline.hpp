#pragma once
// The molecular surface stage shared by `molmesh surface` and `molmesh mesh`: volume model,
// dual contouring, component filtering, quality improvement flow (paper section 5) with
// projection back onto the model, vertex atom owners and the mesh checks, with the options that
// drive it and the JSON "surface" section that reports it.

#include <CLI/CLI.hpp>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "mesher/molecule/molecule.hpp"
#include "mesher/surface/dual_contouring.hpp"
#include "mesher/surface/edge_flips.hpp"
#include "mesher/surface/surface_flow.hpp"
#include "mesher/surface/triangle_mesh.hpp"
#include "mesher/tetmesh/weld_vertices.hpp"
#include "mesher/volume/implicit_model.hpp"
#include "model_options.hpp"

namespace molmesh::cli {

struct SurfaceOptions {
  ModelChoice model;                  // --model, --C, --B, --probe, --cutoff-tolerance, --threads
  double spacing = 1.0;               // --spacing, Å
  bool drop_cavities = false;         // --drop-cavities
  double min_component_volume = 0.0;  // --min-component-volume, Å^3
  bool keep_subresolution_components = false;  // --keep-subresolution-components
  SurfaceFlowOptions flow;            // --flow-steps, --flow-step-scale, --flow-tangential-rate, --no-projection
  int coarsening_levels = 0;          // --coarsen-levels
  double coarsening_tolerance = 0.05; // --coarsen-tolerance, Å
  std::vector<std::string> refinement_regions;  // --refine-region SPEC (as --active-site, but not `all`)
  bool flip_edges = true;             // --no-edge-flips clears it
};

// Registers every option of SurfaceOptions on `command`, the model options included (so a command
// calling this must not call add_model_options itself).
void add_surface_options(CLI::App* command, SurfaceOptions& options);

struct SurfaceResult {
  TriangleMesh mesh;                     // final surface, closed, outward oriented
  std::vector<std::size_t> owners;       // per vertex, index into molecule.atoms (eq. 10)
  std::shared_ptr<const ImplicitModel> model;  // the model the surface is a level set of
  nlohmann::json model_report;           // what build_model() built ("model" JSON section)
  nlohmann::json component_filter;       // components found, cavities found, dropped, dropped below resolution
  nlohmann::json adaptivity;             // coarsening levels, tolerance, regions and cells by size
  nlohmann::json contour_repairs;        // what contouring repaired: pinches, crease crossings, valence-3 vertices
  AspectRatioStatistics aspect_contoured;  // as contoured, before the edge flips
  std::size_t edge_flips = 0;            // flips raising the worst triangles' aspect ratio
  SurfaceFlowStatistics flow;            // quality improvement, before/after
  nlohmann::json untangling;             // the contouring's self-intersections removed after the flow, if any
  SurfaceTopology topology;              // of the final mesh
  std::size_t self_intersecting_pairs = 0;  // of the final mesh
  nlohmann::json timings;                // seconds per stage: model, contour, flow, classify_vertices, check
};

// The balls of the refinement regions (--refine-region specs): a sphere as given, or every atom
// of the selected residues grown by a margin that covers the surface over them whichever atom
// owns it. Throws InputError for a spec that selects nothing.
std::vector<DualContouringOptions::Sphere> refinement_spheres(const Molecule& molecule,
                                                              const std::vector<std::string>& specs);

// Builds the molecular surface of `molecule` as `options` say. Throws InputError for bad options
// or when every component is filtered out.
SurfaceResult build_molecular_surface(const Molecule& molecule, const SurfaceOptions& options);

// The flow with edge flips around it: the contoured caps and folds first, then those the flow's
// moves made, with a quarter of the steps again to settle the new triangles. A second round that
// would leave more self-intersecting pairs than the first is undone. `flips` counts the flips
// kept; `flip_options` says which edges may flip (on the flow's threads).
SurfaceFlowStatistics improve_surface_with_flips(TriangleMesh& mesh, const SurfaceFlowOptions& options,
                                                 const ImplicitModel& model, std::size_t& flips,
                                                 const EdgeFlipOptions& flip_options = {});

// The seconds of the surface's stages (the sum of result.timings): the surface's share of the
// run when the octree builds it along with the volume.
double surface_stage_seconds(const SurfaceResult& result);

// The JSON "surface" section: counts, area and volume of result.mesh, result.topology (so a caller
// that changes the mesh updates the topology), result.self_intersecting_pairs, the aspect ratio
// after the flow, the flow's statistics and, where computed, surface.max_level_set_distance_A.
nlohmann::json surface_section(const SurfaceResult& result);

// Welds vertices of result.mesh closer than `tolerance` (TetGen would merge them silently and
// break the numbering that boundary ids and atom owners rely on), keeping owners and topology in
// step. Returns what was merged.
WeldReport weld_surface_vertices(SurfaceResult& result, double tolerance);

// The aspect ratio summary {min, mean, histogram_bins, histogram}.
nlohmann::json aspect_ratio_json(const AspectRatioStatistics& statistics);

}  // namespace molmesh::cli

// The SSSE finite-element solver: one class per problem, in the shape of deal.II's step-40
// (setup_system / assemble_system / solve / compute_rates / output_results / run), on a
// parallel::fullydistributed triangulation made from the serial solvent mesh.

#include "solver/smoluchowski.hpp"

#include <deal.II/base/function.h>
#include <deal.II/base/index_set.h>
#include <deal.II/base/mpi.h>
#include <deal.II/base/quadrature_lib.h>
#include <deal.II/distributed/fully_distributed_tria.h>
#include <deal.II/dofs/dof_handler.h>
#include <deal.II/dofs/dof_tools.h>
#include <deal.II/fe/fe_simplex_p.h>
#include <deal.II/fe/fe_values.h>
#include <deal.II/fe/fe_system.h>
#include <deal.II/fe/mapping_fe.h>
#include <deal.II/fe/mapping_fe_field.h>
#include <deal.II/lac/la_parallel_vector.h>
#include <deal.II/grid/grid_generator.h>
#include <deal.II/grid/grid_tools.h>
#include <deal.II/grid/manifold_lib.h>
#include <deal.II/grid/tria.h>
#include <deal.II/grid/tria_description.h>
#include <deal.II/lac/affine_constraints.h>
#include <deal.II/lac/dynamic_sparsity_pattern.h>
#include <deal.II/lac/solver_control.h>
#include <deal.II/lac/sparsity_tools.h>
#include <deal.II/lac/trilinos_precondition.h>
#include <deal.II/lac/trilinos_solver.h>
#include <deal.II/lac/trilinos_sparse_matrix.h>
#include <deal.II/lac/trilinos_vector.h>
#include <deal.II/numerics/data_out.h>
#include <deal.II/numerics/vector_tools.h>

#include <Eigen/Core>
#include <chrono>
#include <cmath>
#include <memory>
#include <set>
#include <sstream>
#include <unordered_map>

#include "mesher/core/atomic_file.hpp"
#include "mesher/core/error.hpp"
#include "mesher/core/mesh_ids.hpp"
#include "mesher/core/parallel.hpp"
#include "mesher/tetmesh/radial_extension.hpp"
#include "mesher/tetmesh/uniform_refinement.hpp"
#include "solver/solvent_mesh.hpp"

namespace molmesh {

namespace {

using namespace dealii;

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

bool is_reactive_patch(types::boundary_id id) { return id >= mesh_ids::first_active_site; }

// ---------------------------------------------------------------------------------------------
// Collective error handling: an InputError on one rank must stop every rank, or the others wait
// forever in the next collective call.

template <typename Work>
void run_collectively(const MPI_Comm communicator, Work&& work) {
  std::string message;
  try {
    work();
  } catch (const InputError& error) {
    message = error.what();
  }
  const unsigned failed = Utilities::MPI::max(unsigned(message.empty() ? 0 : 1), communicator);
  if (failed == 0) return;
  if (message.empty()) message = "another MPI rank stopped on bad input (see its message)";
  throw InputError(message);
}

// ---------------------------------------------------------------------------------------------
// Geometry of the boundaries.

struct SphereFit {
  bool is_sphere = false;
  Point<3> center;
  double radius = 0.0;
};

// The least-squares sphere through `points`; `is_sphere` when every point lies within
// `relative_tolerance` × radius of it. Needs 10 points spread in 3-D to decide.
SphereFit fit_sphere(const std::vector<Point<3>>& points, double relative_tolerance) {
  SphereFit fit;
  if (points.size() < 10) return fit;
  std::vector<Eigen::Vector3d> positions;
  for (const Point<3>& p : points) positions.emplace_back(p[0], p[1], p[2]);
  try {
    const FittedSphere sphere = molmesh::fit_sphere(positions);
    fit.center = Point<3>(sphere.center.x(), sphere.center.y(), sphere.center.z());
    fit.radius = sphere.radius;
    fit.is_sphere = sphere.max_deviation <= relative_tolerance * sphere.radius;
  } catch (const InputError&) {
    // Coplanar or repeated points: no sphere.
  }
  return fit;
}

std::map<types::boundary_id, std::vector<Point<3>>> boundary_vertices(const Triangulation<3>& mesh) {
  std::map<types::boundary_id, std::set<unsigned>> indices;
  for (const auto& cell : mesh.active_cell_iterators())
    for (const auto& face : cell->face_iterators())
      if (face->at_boundary())
        for (unsigned v = 0; v < face->n_vertices(); ++v) indices[face->boundary_id()].insert(face->vertex_index(v));
  std::map<types::boundary_id, std::vector<Point<3>>> points;
  for (const auto& [id, set] : indices)
    for (unsigned v : set) points[id].push_back(mesh.get_vertices()[v]);
  return points;
}

struct BoundaryGeometry {
  std::map<types::boundary_id, SphereFit> spheres;  // boundaries that are spheres
  Point<3> outer_center;
  double outer_radius = 0.0;
  bool outer_is_sphere = false;
};

// Vertices placed on a sphere by a mesher sit on it to rounding; flat facets fail by far more.
constexpr double sphere_tolerance = 1e-5;

BoundaryGeometry analyse_boundaries(const Triangulation<3>& mesh) {
  BoundaryGeometry geometry;
  const auto vertices = boundary_vertices(mesh);
  for (const auto& [id, points] : vertices) {
    const SphereFit fit = fit_sphere(points, sphere_tolerance);
    if (fit.is_sphere) geometry.spheres[id] = fit;
  }
  const auto outer = vertices.find(mesh_ids::outer_boundary);
  if (outer == vertices.end()) return geometry;
  const auto sphere = geometry.spheres.find(mesh_ids::outer_boundary);
  if (sphere != geometry.spheres.end()) {
    geometry.outer_center = sphere->second.center;
    geometry.outer_radius = sphere->second.radius;
    geometry.outer_is_sphere = true;
    return geometry;
  }
  // Not a sphere (a box, say): the equal-area sphere about the vertices' centroid.
  Point<3> centroid;
  for (const Point<3>& p : outer->second) centroid += p / double(outer->second.size());
  double area = 0.0;
  for (const auto& cell : mesh.active_cell_iterators())
    for (const auto& face : cell->face_iterators())
      if (face->at_boundary() && face->boundary_id() == mesh_ids::outer_boundary) area += face->measure();
  geometry.outer_center = centroid;
  geometry.outer_radius = std::sqrt(area / (4.0 * M_PI));
  return geometry;
}

// ---------------------------------------------------------------------------------------------
// Quadrature where βW varies fast: the base rule repeated on the 8 (or 64) sub-tetrahedra of
// the reference tetrahedron's red refinement.

Quadrature<3> composite_on_subtetrahedra(const Quadrature<3>& base) {
  const Point<3> v[4] = {Point<3>(0, 0, 0), Point<3>(1, 0, 0), Point<3>(0, 1, 0), Point<3>(0, 0, 1)};
  auto mid = [&](int a, int b) { return Point<3>((v[a] + v[b]) / 2.0); };
  const Point<3> m01 = mid(0, 1), m02 = mid(0, 2), m03 = mid(0, 3), m12 = mid(1, 2), m13 = mid(1, 3),
                 m23 = mid(2, 3);
  // Four corner tetrahedra and the octahedron cut along its diagonal m02–m13.
  const std::array<std::array<Point<3>, 4>, 8> children = {{{v[0], m01, m02, m03},
                                                            {m01, v[1], m12, m13},
                                                            {m02, m12, v[2], m23},
                                                            {m03, m13, m23, v[3]},
                                                            {m02, m13, m01, m12},
                                                            {m02, m13, m12, m23},
                                                            {m02, m13, m23, m03},
                                                            {m02, m13, m03, m01}}};
  std::vector<Point<3>> points;
  std::vector<double> weights;
  for (const auto& child : children) {
    const Tensor<1, 3> e1 = child[1] - child[0], e2 = child[2] - child[0], e3 = child[3] - child[0];
    const double jacobian = std::abs(e1 * cross_product_3d(e2, e3));  // 1/8 for every child
    for (unsigned q = 0; q < base.size(); ++q) {
      const Point<3>& xi = base.point(q);
      points.push_back(child[0] + xi[0] * e1 + xi[1] * e2 + xi[2] * e3);
      weights.push_back(base.weight(q) * jacobian);
    }
  }
  return Quadrature<3>(points, weights);
}

// βW varying by more than this over a cell gets the 8-fold rule, by 4× more the 64-fold rule.
constexpr double composite_threshold = 1.0;

// ---------------------------------------------------------------------------------------------

class SmoluchowskiProblem {
 public:
  SmoluchowskiProblem(const Triangulation<3>& serial_mesh, const BoundaryGeometry& geometry,
                      const ElectrostaticPotential& potential, const SmoluchowskiParameters& parameters,
                      MPI_Comm communicator);
  RateLevel run(unsigned level, bool write_output);
  std::size_t refined_quadrature_cells() const { return refined_quadrature_cells_; }

 private:
  void make_distributed_mesh(const Triangulation<3>& serial_mesh);
  void make_curved_mapping();
  void setup_system();
  void assemble_system();
  unsigned solve();
  std::vector<SiteRate> compute_rates();
  void output_results() const;

  double beta_w(const Point<3>& x) const;
  // βW at the solution's nodes, so that assembly interpolates it instead of summing over every
  // charge at every quadrature point.
  void interpolate_energy();
  // βW at the quadrature points of `values` from the cell's nodal values.
  template <typename Values>
  void energy_at_quadrature_points(const Values& values, std::vector<double>& energy) const;
  // Stiffness and load of one cell, without constraints: the Slotboom form plus the Robin
  // terms of partially reactive patches and of the asymptotic outer condition.
  void local_system(const typename DoFHandler<3>::active_cell_iterator& cell, FullMatrix<double>& matrix,
                    Vector<double>& load);
  FEValues<3>& cell_values_for(const typename DoFHandler<3>::active_cell_iterator& cell);
  bool is_absorbing(types::boundary_id id) const;

  MPI_Comm communicator_;
  const BoundaryGeometry& geometry_;
  const ElectrostaticPotential& potential_;
  const SmoluchowskiParameters& parameters_;

  // On one rank the serial mesh itself (a distributed copy would cost more than the solve); on
  // several, a parallel::fullydistributed triangulation made from its flattened copy.
  const Triangulation<3>* triangulation_ = nullptr;
  std::unique_ptr<Triangulation<3>> distributed_triangulation_;
  FE_SimplexP<3> fe_;
  DoFHandler<3> dof_handler_;
  // The isoparametric geometry: node positions of degree `degree`, on the sphere where the
  // boundary is one (MappingFE alone would keep every face flat).
  FESystem<3> geometry_fe_;
  DoFHandler<3> geometry_dofs_;
  LinearAlgebra::distributed::Vector<double> node_positions_;
  std::unique_ptr<MappingFEField<3, 3, LinearAlgebra::distributed::Vector<double>>> curved_mapping_;
  const Mapping<3>* mapping_ = nullptr;
  QGaussSimplex<3> base_quadrature_;
  Quadrature<3> fine_quadrature_, finest_quadrature_;
  QGaussSimplex<2> face_quadrature_;
  std::unique_ptr<FEValues<3>> base_values_, fine_values_, finest_values_;
  std::unique_ptr<FEFaceValues<3>> face_values_;

  IndexSet owned_dofs_, relevant_dofs_;
  LinearAlgebra::distributed::Vector<double> nodal_energy_;
  Vector<double> cell_energy_;  // nodal βW of the cell being integrated
  std::vector<double> quadrature_energy_;
  AffineConstraints<double> constraints_;
  TrilinosWrappers::SparseMatrix system_matrix_;
  TrilinosWrappers::MPI::Vector solution_owned_, system_rhs_;
  TrilinosWrappers::MPI::Vector solution_;  // with ghosts
  std::size_t refined_quadrature_cells_ = 0;
  double amg_setup_seconds_ = 0.0;
};

SmoluchowskiProblem::SmoluchowskiProblem(const Triangulation<3>& serial_mesh, const BoundaryGeometry& geometry,
                                         const ElectrostaticPotential& potential,
                                         const SmoluchowskiParameters& parameters, MPI_Comm communicator)
    : communicator_(communicator),
      geometry_(geometry),
      potential_(potential),
      parameters_(parameters),
      fe_(parameters.degree),
      geometry_fe_(FE_SimplexP<3>(parameters.degree), 3),

      base_quadrature_(parameters.degree + 2),
      fine_quadrature_(composite_on_subtetrahedra(base_quadrature_)),
      finest_quadrature_(composite_on_subtetrahedra(fine_quadrature_)),
      face_quadrature_(parameters.degree + 2) {
  make_distributed_mesh(serial_mesh);
  make_curved_mapping();
  const UpdateFlags flags = update_values | update_gradients | update_quadrature_points | update_JxW_values;
  base_values_ = std::make_unique<FEValues<3>>(*mapping_, fe_, base_quadrature_, flags);
  fine_values_ = std::make_unique<FEValues<3>>(*mapping_, fe_, fine_quadrature_, flags);
  finest_values_ = std::make_unique<FEValues<3>>(*mapping_, fe_, finest_quadrature_, flags);
  face_values_ = std::make_unique<FEFaceValues<3>>(*mapping_, fe_, face_quadrature_,
                                                   update_values | update_quadrature_points | update_JxW_values);
}

void SmoluchowskiProblem::make_distributed_mesh(const Triangulation<3>& serial_mesh) {
  const unsigned ranks = Utilities::MPI::n_mpi_processes(communicator_);
  if (ranks == 1) {
    triangulation_ = &serial_mesh;
  } else {
    Triangulation<3> flat;
    GridGenerator::flatten_triangulation(serial_mesh, flat);
    GridTools::partition_triangulation(ranks, flat);
    auto distributed = std::make_unique<parallel::fullydistributed::Triangulation<3>>(communicator_);
    for (const auto& [id, sphere] : geometry_.spheres) distributed->set_manifold(id, SphericalManifold<3>(sphere.center));
    distributed->create_triangulation(
        TriangulationDescription::Utilities::create_description_from_triangulation(flat, communicator_));
    distributed_triangulation_ = std::move(distributed);
    triangulation_ = distributed_triangulation_.get();
  }
  dof_handler_.reinit(*triangulation_);
  geometry_dofs_.reinit(*triangulation_);
}

// Whether a node of the straight cell lies on its face: a convex cell meets the plane of a face
// in that face alone.
template <typename FaceIterator>
bool lies_on_flat_face(const Point<3>& node, const FaceIterator& face) {
  const Tensor<1, 3> normal = cross_product_3d(face->vertex(1) - face->vertex(0), face->vertex(2) - face->vertex(0));
  return std::abs(normal * (node - face->vertex(0))) <= 1e-9 * normal.norm() * face->diameter();
}

// The affine image of a reference-tetrahedron point in a straight-sided cell.
template <typename CellIterator>
Point<3> straight_cell_point(const CellIterator& cell, const Point<3>& unit) {
  const double weights[4] = {1.0 - unit[0] - unit[1] - unit[2], unit[0], unit[1], unit[2]};
  Point<3> x;
  for (unsigned v = 0; v < 4; ++v) x += weights[v] * cell->vertex(v);
  return x;
}

void SmoluchowskiProblem::make_curved_mapping() {
  geometry_dofs_.distribute_dofs(geometry_fe_);
  IndexSet relevant;
  DoFTools::extract_locally_relevant_dofs(geometry_dofs_, relevant);
  node_positions_.reinit(geometry_dofs_.locally_owned_dofs(), relevant, communicator_);
  const IndexSet& owned = geometry_dofs_.locally_owned_dofs();
  const std::vector<Point<3>>& unit_nodes = geometry_fe_.get_unit_support_points();
  std::vector<types::global_dof_index> dofs(geometry_fe_.n_dofs_per_cell());
  // Straight positions first; then every node on a spherical face moves onto the sphere. A node
  // is shared by cells that may not all see that face (they touch it by an edge), so the
  // projection must come last, and from ghost cells too.
  for (const bool project : {false, true}) {
    for (const auto& cell : geometry_dofs_.active_cell_iterators()) {
      if (project ? cell->is_artificial() : !cell->is_locally_owned()) continue;
      cell->get_dof_indices(dofs);
      for (unsigned i = 0; i < dofs.size(); ++i) {
        if (!owned.is_element(dofs[i])) continue;
        Point<3> node = straight_cell_point(cell, unit_nodes[i]);
        bool on_sphere = false;
        for (const unsigned f : cell->face_indices()) {
          if (!project || !cell->face(f)->at_boundary()) continue;
          const auto sphere = geometry_.spheres.find(cell->face(f)->boundary_id());
          if (sphere == geometry_.spheres.end() || !lies_on_flat_face(node, cell->face(f))) continue;
          const Tensor<1, 3> radial = node - sphere->second.center;
          node = sphere->second.center + (sphere->second.radius / radial.norm()) * radial;
          on_sphere = true;
          break;
        }
        if (!project || on_sphere) node_positions_(dofs[i]) = node[geometry_fe_.system_to_component_index(i).first];
      }
    }
  }
  node_positions_.update_ghost_values();
  curved_mapping_ =
      std::make_unique<MappingFEField<3, 3, LinearAlgebra::distributed::Vector<double>>>(geometry_dofs_, node_positions_);
  mapping_ = curved_mapping_.get();
}

bool SmoluchowskiProblem::is_absorbing(types::boundary_id id) const {
  return is_reactive_patch(id) && parameters_.reactivity_A_per_us.count(int(id)) == 0;
}

double SmoluchowskiProblem::beta_w(const Point<3>& x) const {
  if (parameters_.ligand_charge == 0.0) return 0.0;
  const double value = parameters_.ligand_charge * potential_.potential(Eigen::Vector3d(x[0], x[1], x[2]));
  if (!std::isfinite(value)) {
    std::ostringstream text;
    text << "the potential is not finite at (" << x[0] << ", " << x[1] << ", " << x[2] << ")";
    throw InputError(text.str());
  }
  return value;
}

void SmoluchowskiProblem::setup_system() {
  dof_handler_.distribute_dofs(fe_);
  owned_dofs_ = dof_handler_.locally_owned_dofs();
  DoFTools::extract_locally_relevant_dofs(dof_handler_, relevant_dofs_);
  interpolate_energy();

  constraints_.clear();
  constraints_.reinit(relevant_dofs_);
  std::set<types::boundary_id> absorbing;
  for (const auto& cell : triangulation_->active_cell_iterators())
    for (const auto& face : cell->face_iterators())
      if (face->at_boundary() && is_absorbing(face->boundary_id())) absorbing.insert(face->boundary_id());
  for (const types::boundary_id id : absorbing)
    VectorTools::interpolate_boundary_values(*mapping_, dof_handler_, id, Functions::ZeroFunction<3>(), constraints_);
  if (parameters_.outer_condition == OuterBoundaryCondition::bulk_density) {
    // u = p_bulk e^{βW} with p_bulk = 1 (rates are per unit bulk density).
    const auto bulk = [this](const Point<3>& x) { return std::exp(beta_w(x)); };
    VectorTools::interpolate_boundary_values(*mapping_, dof_handler_, mesh_ids::outer_boundary,
                                             ScalarFunctionFromFunctionObject<3>(bulk), constraints_);
  }
  constraints_.close();

  DynamicSparsityPattern pattern(relevant_dofs_);
  DoFTools::make_sparsity_pattern(dof_handler_, pattern, constraints_, false);
  SparsityTools::distribute_sparsity_pattern(pattern, owned_dofs_, communicator_, relevant_dofs_);
  system_matrix_.reinit(owned_dofs_, owned_dofs_, pattern, communicator_);
  solution_owned_.reinit(owned_dofs_, communicator_);
  system_rhs_.reinit(owned_dofs_, communicator_);
  solution_.reinit(owned_dofs_, relevant_dofs_, communicator_);
}

void SmoluchowskiProblem::interpolate_energy() {
  nodal_energy_.reinit(owned_dofs_, relevant_dofs_, communicator_);
  cell_energy_.reinit(fe_.n_dofs_per_cell());
  if (parameters_.ligand_charge == 0.0) return;
  std::map<types::global_dof_index, Point<3>> support_points;
  DoFTools::map_dofs_to_support_points(*mapping_, dof_handler_, support_points);
  std::vector<std::pair<types::global_dof_index, Point<3>>> nodes;
  for (const auto& node : support_points)
    if (owned_dofs_.is_element(node.first)) nodes.push_back(node);
  std::vector<double> energy(nodes.size());
  const unsigned ranks = Utilities::MPI::n_mpi_processes(communicator_);
  const int threads = std::max(1, resolve_thread_count(0) / int(ranks));
  run_collectively(communicator_, [&] {
    parallel_for_chunks(nodes.size(), 256, threads, [&](std::size_t begin, std::size_t end) {
      for (std::size_t n = begin; n < end; ++n) energy[n] = beta_w(nodes[n].second);
    });
  });
  for (std::size_t n = 0; n < nodes.size(); ++n) nodal_energy_(nodes[n].first) = energy[n];
  nodal_energy_.update_ghost_values();
}

template <typename Values>
void SmoluchowskiProblem::energy_at_quadrature_points(const Values& values, std::vector<double>& energy) const {
  energy.assign(values.n_quadrature_points, 0.0);
  if (parameters_.ligand_charge == 0.0) return;
  for (unsigned q = 0; q < values.n_quadrature_points; ++q)
    for (unsigned i = 0; i < fe_.n_dofs_per_cell(); ++i) energy[q] += cell_energy_[i] * values.shape_value(i, q);
}

FEValues<3>& SmoluchowskiProblem::cell_values_for(const typename DoFHandler<3>::active_cell_iterator& cell) {
  base_values_->reinit(cell);
  cell->get_dof_values(nodal_energy_, cell_energy_);
  if (parameters_.ligand_charge == 0.0) return *base_values_;
  const auto [lowest, highest] = std::minmax_element(cell_energy_.begin(), cell_energy_.end());
  const double variation = *highest - *lowest;
  if (variation <= composite_threshold) return *base_values_;
  ++refined_quadrature_cells_;
  FEValues<3>& values = variation <= 4.0 * composite_threshold ? *fine_values_ : *finest_values_;
  values.reinit(cell);
  return values;
}

void SmoluchowskiProblem::local_system(const typename DoFHandler<3>::active_cell_iterator& cell,
                                       FullMatrix<double>& matrix, Vector<double>& load) {
  const unsigned n = fe_.n_dofs_per_cell();
  matrix.reinit(n, n);
  load.reinit(n);
  const double diffusion = parameters_.diffusion_A2_per_us;
  FEValues<3>& values = cell_values_for(cell);
  energy_at_quadrature_points(values, quadrature_energy_);
  for (unsigned q = 0; q < values.n_quadrature_points; ++q) {
    const double weight = diffusion * std::exp(-quadrature_energy_[q]) * values.JxW(q);
    for (unsigned i = 0; i < n; ++i) {
      const Tensor<1, 3> grad_i = values.shape_grad(i, q);
      for (unsigned j = 0; j <= i; ++j) matrix(i, j) += weight * (grad_i * values.shape_grad(j, q));
    }
  }
  for (unsigned i = 0; i < n; ++i)
    for (unsigned j = 0; j < i; ++j) matrix(j, i) = matrix(i, j);

  for (const unsigned f : cell->face_indices()) {
    if (!cell->face(f)->at_boundary()) continue;
    const types::boundary_id id = cell->face(f)->boundary_id();
    const auto reactivity = parameters_.reactivity_A_per_us.find(int(id));
    const bool robin_patch = is_reactive_patch(id) && reactivity != parameters_.reactivity_A_per_us.end();
    const bool robin_outer = id == mesh_ids::outer_boundary &&
                             parameters_.outer_condition == OuterBoundaryCondition::asymptotic_robin;
    if (!robin_patch && !robin_outer) continue;
    face_values_->reinit(cell, f);
    energy_at_quadrature_points(*face_values_, quadrature_energy_);
    for (unsigned q = 0; q < face_values_->n_quadrature_points; ++q) {
      const Point<3>& x = face_values_->quadrature_point(q);
      // Partially reactive: n·J = κ p = κ e^{−βW} u. Asymptotic outer: D e^{−βW} ∂u/∂r =
      // D (p_bulk − u)/r, from the far field u ≈ p_bulk (1 − k/(4πD r)).
      const double coefficient = robin_patch ? reactivity->second * std::exp(-quadrature_energy_[q])
                                             : diffusion / x.distance(geometry_.outer_center);
      const double weight = coefficient * face_values_->JxW(q);
      for (unsigned i = 0; i < n; ++i) {
        const double phi_i = face_values_->shape_value(i, q);
        if (phi_i == 0.0) continue;
        for (unsigned j = 0; j < n; ++j) matrix(i, j) += weight * phi_i * face_values_->shape_value(j, q);
        if (robin_outer) load(i) += weight * phi_i;  // × p_bulk = 1
      }
    }
  }
}

void SmoluchowskiProblem::assemble_system() {
  system_matrix_ = 0;
  system_rhs_ = 0;
  refined_quadrature_cells_ = 0;
  FullMatrix<double> matrix;
  Vector<double> load;
  std::vector<types::global_dof_index> dofs(fe_.n_dofs_per_cell());
  run_collectively(communicator_, [&] {
    for (const auto& cell : dof_handler_.active_cell_iterators()) {
      if (!cell->is_locally_owned()) continue;
      local_system(cell, matrix, load);
      cell->get_dof_indices(dofs);
      constraints_.distribute_local_to_global(matrix, load, dofs, system_matrix_, system_rhs_);
    }
  });
  system_matrix_.compress(VectorOperation::add);
  system_rhs_.compress(VectorOperation::add);
  refined_quadrature_cells_ = Utilities::MPI::sum(refined_quadrature_cells_, communicator_);
}

unsigned SmoluchowskiProblem::solve() {
  SolverControl control(parameters_.max_iterations, parameters_.relative_tolerance * system_rhs_.l2_norm());
  TrilinosWrappers::SolverCG cg(control);
  TrilinosWrappers::PreconditionAMG amg;
  TrilinosWrappers::PreconditionAMG::AdditionalData amg_data;
  amg_data.elliptic = true;
  amg_data.higher_order_elements = parameters_.degree > 1;
  amg_data.smoother_sweeps = 2;
  amg_data.aggregation_threshold = 0.02;
  const auto setup_start = std::chrono::steady_clock::now();
  amg.initialize(system_matrix_, amg_data);
  amg_setup_seconds_ = seconds_since(setup_start);
  try {
    cg.solve(system_matrix_, solution_owned_, system_rhs_, amg);
  } catch (const SolverControl::NoConvergence& failure) {
    std::ostringstream text;
    text << "the linear solver did not converge in " << failure.last_step << " iterations (residual "
         << failure.last_residual << "); the mesh may hold degenerate cells or the potential may be "
         << "extreme — check `molmesh quality` and the potential";
    throw InputError(text.str());
  }
  constraints_.distribute(solution_owned_);
  solution_ = solution_owned_;
  return control.last_step();
}

std::vector<SiteRate> SmoluchowskiProblem::compute_rates() {
  // Every reactive patch of the whole mesh, in id order, so all ranks agree.
  std::set<int> patch_ids;
  for (const auto& cell : triangulation_->active_cell_iterators())
    for (const auto& face : cell->face_iterators())
      if (face->at_boundary() && is_reactive_patch(face->boundary_id())) patch_ids.insert(int(face->boundary_id()));
  const std::vector<int> local_ids(patch_ids.begin(), patch_ids.end());
  std::set<int> all_ids;
  for (const auto& ids : Utilities::MPI::all_gather(communicator_, local_ids)) all_ids.insert(ids.begin(), ids.end());
  std::vector<int> ids(all_ids.begin(), all_ids.end());
  std::map<int, std::size_t> site_of_id;
  for (std::size_t s = 0; s < ids.size(); ++s) site_of_id[ids[s]] = s;

  // The sites each absorbing degree of freedom lies on. A node on the rim between two patches
  // carries flux into both; its residual is split equally between them.
  std::unordered_map<types::global_dof_index, std::vector<std::size_t>> sites_of_dof;
  std::vector<types::global_dof_index> face_dofs;
  for (const auto& cell : dof_handler_.active_cell_iterators()) {
    if (cell->is_artificial()) continue;
    for (const unsigned f : cell->face_indices()) {
      const auto face = cell->face(f);
      if (!face->at_boundary() || !is_absorbing(face->boundary_id())) continue;
      face_dofs.resize(fe_.n_dofs_per_face(f));
      face->get_dof_indices(face_dofs);
      const std::size_t site = site_of_id.at(int(face->boundary_id()));
      for (const auto dof : face_dofs) {
        std::vector<std::size_t>& sites = sites_of_dof[dof];
        if (std::find(sites.begin(), sites.end(), site) == sites.end()) sites.push_back(site);
      }
    }
  }

  std::vector<double> flux(ids.size(), 0.0), area(ids.size(), 0.0);
  FullMatrix<double> matrix;
  Vector<double> load, local_solution(fe_.n_dofs_per_cell()), residual(fe_.n_dofs_per_cell());
  std::vector<types::global_dof_index> dofs(fe_.n_dofs_per_cell());
  run_collectively(communicator_, [&] {
    for (const auto& cell : dof_handler_.active_cell_iterators()) {
      if (!cell->is_locally_owned()) continue;
      cell->get_dof_indices(dofs);
      cell->get_dof_values(solution_, local_solution);
      cell->get_dof_values(nodal_energy_, cell_energy_);
      for (const unsigned f : cell->face_indices()) {
        const auto face = cell->face(f);
        if (!face->at_boundary() || !is_reactive_patch(face->boundary_id())) continue;
        const std::size_t site = site_of_id.at(int(face->boundary_id()));
        face_values_->reinit(cell, f);
        energy_at_quadrature_points(*face_values_, quadrature_energy_);
        const auto reactivity = parameters_.reactivity_A_per_us.find(int(face->boundary_id()));
        for (unsigned q = 0; q < face_values_->n_quadrature_points; ++q) {
          area[site] += face_values_->JxW(q);
          if (reactivity == parameters_.reactivity_A_per_us.end()) continue;
          double u = 0.0;
          for (unsigned i = 0; i < dofs.size(); ++i) u += local_solution[i] * face_values_->shape_value(i, q);
          flux[site] += reactivity->second * std::exp(-quadrature_energy_[q]) * u *
                        face_values_->JxW(q);
        }
      }
      bool touches_absorbing = false;
      for (const auto dof : dofs) touches_absorbing |= sites_of_dof.count(dof) > 0;
      if (!touches_absorbing) continue;
      // Residual of the unconstrained weak form at the absorbing degrees of freedom: minus the
      // flux into the patch, since a(u, φ_j) = ∫ D e^{−βW} ∂u/∂n_out φ_j over the boundary.
      local_system(cell, matrix, load);
      matrix.vmult(residual, local_solution);
      residual -= load;
      for (unsigned i = 0; i < dofs.size(); ++i) {
        const auto it = sites_of_dof.find(dofs[i]);
        if (it == sites_of_dof.end()) continue;
        for (const std::size_t site : it->second) flux[site] -= residual[i] / double(it->second.size());
      }
    }
  });
  MPI_Allreduce(MPI_IN_PLACE, flux.data(), int(flux.size()), MPI_DOUBLE, MPI_SUM, communicator_);
  MPI_Allreduce(MPI_IN_PLACE, area.data(), int(area.size()), MPI_DOUBLE, MPI_SUM, communicator_);

  std::vector<SiteRate> sites;
  for (std::size_t s = 0; s < ids.size(); ++s) {
    SiteRate rate;
    rate.boundary_id = ids[s];
    rate.name = mesh_ids::boundary_name(ids[s]);
    rate.absorbing = is_absorbing(types::boundary_id(ids[s]));
    rate.area_A2 = area[s];
    rate.rate_A3_per_us = flux[s];
    sites.push_back(rate);
  }
  return sites;
}

void SmoluchowskiProblem::output_results() const {
  // Nodal fields: u, βW and the density p = u e^{−βW}; per cell, the flux magnitude
  // |J| = D e^{−βW} |∇u| at the cell's centre.
  LinearAlgebra::distributed::Vector<double> density(owned_dofs_, relevant_dofs_, communicator_);
  for (const auto dof : owned_dofs_) density(dof) = solution_(dof) * std::exp(-nodal_energy_(dof));
  density.update_ghost_values();
  Vector<float> flux(triangulation_->n_active_cells());
  const Quadrature<3> centre(Point<3>(0.25, 0.25, 0.25));
  FEValues<3> values(*mapping_, fe_, centre, update_values | update_gradients);
  std::vector<Tensor<1, 3>> gradient(1);
  std::vector<double> energy(1);
  for (const auto& cell : dof_handler_.active_cell_iterators()) {
    if (!cell->is_locally_owned()) continue;
    values.reinit(cell);
    values.get_function_gradients(solution_, gradient);
    values.get_function_values(nodal_energy_, energy);
    flux[cell->active_cell_index()] = float(parameters_.diffusion_A2_per_us * std::exp(-energy[0]) * gradient[0].norm());
  }
  DataOut<3> data_out;
  data_out.attach_dof_handler(dof_handler_);
  data_out.add_data_vector(solution_, "u");
  data_out.add_data_vector(density, "p");
  data_out.add_data_vector(nodal_energy_, "beta_W");
  data_out.add_data_vector(flux, "flux_magnitude", DataOut<3>::type_cell_data);
  data_out.build_patches(*mapping_, parameters_.degree);

  const unsigned rank = Utilities::MPI::this_mpi_process(communicator_);
  const unsigned ranks = Utilities::MPI::n_mpi_processes(communicator_);
  const std::string prefix = parameters_.output_prefix;
  auto piece_name = [&](unsigned r) { return prefix + (ranks > 1 ? "_" + std::to_string(r) : "") + ".vtu"; };
  run_collectively(communicator_, [&] {
    DataOutBase::VtkFlags flags;
    flags.compression_level = DataOutBase::VtkFlags::best_speed;
    data_out.set_flags(flags);
    write_file_atomically(piece_name(rank), [&](std::ostream& out) { data_out.write_vtu(out); });
    if (ranks > 1 && rank == 0) {
      std::vector<std::string> pieces;
      for (unsigned r = 0; r < ranks; ++r) {
        const std::string path = piece_name(r);
        pieces.push_back(path.substr(path.find_last_of('/') + 1));
      }
      write_file_atomically(prefix + ".pvtu", [&](std::ostream& out) { data_out.write_pvtu_record(out, pieces); });
    }
  });
}

RateLevel SmoluchowskiProblem::run(unsigned level, bool write_output) {
  RateLevel result;
  result.level = level;
  auto start = std::chrono::steady_clock::now();
  setup_system();
  result.timings_s["setup"] = seconds_since(start);

  start = std::chrono::steady_clock::now();
  assemble_system();
  result.timings_s["assemble"] = seconds_since(start);

  start = std::chrono::steady_clock::now();
  result.iterations = solve();
  result.timings_s["solve"] = seconds_since(start);  // including the AMG set-up
  result.timings_s["amg_setup"] = amg_setup_seconds_;

  start = std::chrono::steady_clock::now();
  result.sites = compute_rates();
  result.timings_s["rates"] = seconds_since(start);
  for (const SiteRate& site : result.sites) result.total_A3_per_us += site.rate_A3_per_us;
  const double b = geometry_.outer_radius;
  result.infinite_outer_A3_per_us =
      parameters_.outer_condition == OuterBoundaryCondition::asymptotic_robin || result.total_A3_per_us <= 0.0
          ? result.total_A3_per_us
          : 1.0 / (1.0 / result.total_A3_per_us + 1.0 / (4.0 * M_PI * parameters_.diffusion_A2_per_us * b));

  if (write_output) {
    start = std::chrono::steady_clock::now();
    output_results();
    result.timings_s["output"] = seconds_since(start);
  }
  result.cells = triangulation_->n_global_active_cells();
  result.dofs = dof_handler_.n_dofs();
  return result;
}

// The mesh must have what the boundary conditions need, and only ids they know.
void check_boundary_ids(const Triangulation<3>& mesh, const std::string& path, const SolventMeshSummary& summary) {
  std::set<types::boundary_id> ids;
  for (const auto& cell : mesh.active_cell_iterators())
    for (const auto& face : cell->face_iterators())
      if (face->at_boundary()) ids.insert(face->boundary_id());
  bool has_patch = false;
  for (const types::boundary_id id : ids) {
    if (is_reactive_patch(id)) {
      has_patch = true;
    } else if (id != mesh_ids::molecular_surface && id != mesh_ids::outer_boundary) {
      throw InputError("mesh " + path + " has boundary id " + std::to_string(id) +
                       ", which is none of 1 (molecular_surface), 2 (outer_boundary) or 10+i (active_site_i)");
    }
  }
  // A patch sealed off from the bulk is an answer (rate 0), not an error: see SiteRate.
  for (const auto& [id, faces] : summary.dropped_cavity_faces)
    has_patch = has_patch || is_reactive_patch(types::boundary_id(id));
  if (!has_patch)
    throw InputError("mesh " + path + " has no reactive patch (boundary id 10 or above, active_site_i); "
                     "mesh it with --active-site");
  if (!ids.count(mesh_ids::outer_boundary))
    throw InputError("mesh " + path + " has no outer boundary (boundary id 2, outer_boundary)");
}

// A map that stops short of a reactive patch would hand it the far-field estimate silently.
void check_potential_covers_patches(const Triangulation<3>& mesh, const ElectrostaticPotential& potential,
                                    const SmoluchowskiParameters& parameters) {
  const auto* grids = dynamic_cast<const GridPotential*>(&potential);
  if (grids == nullptr || parameters.ligand_charge == 0.0) return;
  for (const auto& cell : mesh.active_cell_iterators())
    for (const auto& face : cell->face_iterators()) {
      if (!face->at_boundary()) continue;
      const bool patch = is_reactive_patch(face->boundary_id());
      for (unsigned v = 0; v < face->n_vertices(); ++v) {
        const Point<3>& x = face->vertex(v);
        const Eigen::Vector3d point(x[0], x[1], x[2]);
        if (grids->covers(point)) continue;
        std::ostringstream text;
        text << "the potential maps do not cover " << (patch ? "the reactive patch " : "the mesh ")
             << mesh_ids::boundary_name(int(face->boundary_id())) << " at (" << x[0] << ", " << x[1] << ", " << x[2]
             << "); compute the map on a grid that contains " << (patch ? "every reactive patch" : "the whole mesh, or give --pqr for the far field");
        if (patch || !grids->has_fallback()) throw InputError(text.str());
      }
    }
}

}  // namespace

void check_parameters(const SmoluchowskiParameters& parameters) {
  if (!(parameters.diffusion_A2_per_us > 0.0) || !std::isfinite(parameters.diffusion_A2_per_us))
    throw InputError("the diffusion coefficient must be positive (A^2/us), got " +
                     std::to_string(parameters.diffusion_A2_per_us));
  if (!std::isfinite(parameters.ligand_charge)) throw InputError("the ligand charge must be finite");
  if (parameters.degree < 1 || parameters.degree > 2)
    throw InputError("the finite-element degree must be 1 or 2, got " + std::to_string(parameters.degree));
  for (const auto& [id, kappa] : parameters.reactivity_A_per_us) {
    if (id < mesh_ids::first_active_site)
      throw InputError("a reactivity was given for boundary id " + std::to_string(id) +
                       ", which is not a reactive patch (ids 10 and above)");
    if (!(kappa > 0.0) || !std::isfinite(kappa))
      throw InputError("the reactivity of " + mesh_ids::boundary_name(id) + " must be positive (A/us), got " +
                       std::to_string(kappa));
  }
  if (parameters.refinements > 4)
    throw InputError("at most 4 uniform refinements (each multiplies the cells by 8), got " +
                     std::to_string(parameters.refinements));
  if (!(parameters.relative_tolerance > 0.0 && parameters.relative_tolerance < 1.0))
    throw InputError("the solver tolerance must lie in (0, 1)");
}

namespace {

// Records on each site the faces the mesh import dropped with sealed pockets, and lists the
// sites that were dropped whole, with rate 0.
void add_sealed_faces(RateLevel& level, const SolventMeshSummary& mesh_summary, const SmoluchowskiParameters& parameters) {
  for (const auto& [id, faces] : mesh_summary.dropped_cavity_faces) {
    if (!is_reactive_patch(types::boundary_id(id))) continue;
    auto site = std::find_if(level.sites.begin(), level.sites.end(), [&](const SiteRate& s) { return s.boundary_id == id; });
    if (site == level.sites.end()) {
      SiteRate sealed;
      sealed.boundary_id = id;
      sealed.name = mesh_ids::boundary_name(id);
      sealed.absorbing = parameters.reactivity_A_per_us.count(id) == 0;
      level.sites.push_back(sealed);
      site = level.sites.end() - 1;
    }
    site->sealed_faces = faces;
  }
  std::sort(level.sites.begin(), level.sites.end(),
            [](const SiteRate& a, const SiteRate& b) { return a.boundary_id < b.boundary_id; });
}

// The spheres as deal.II manifolds, for deal.II's own geometry queries (the distributed copy
// keeps the manifold ids); make_curved_mapping and refine_uniformly place nodes on them
// themselves.
void attach_spherical_manifolds(Triangulation<3>& mesh, const BoundaryGeometry& geometry) {
  for (const auto& [id, sphere] : geometry.spheres) {
    mesh.set_manifold(id, SphericalManifold<3>(sphere.center));
    for (const auto& cell : mesh.active_cell_iterators())
      for (const auto& face : cell->face_iterators())
        if (face->at_boundary() && face->boundary_id() == id) face->set_all_manifold_ids(id);
  }
}

std::map<int, CurvedBoundary> curved_boundaries(const BoundaryGeometry& geometry) {
  std::map<int, CurvedBoundary> curved;
  for (const auto& [id, sphere] : geometry.spheres)
    curved[int(id)] = {Eigen::Vector3d(sphere.center[0], sphere.center[1], sphere.center[2]), sphere.radius};
  return curved;
}

SmoluchowskiResult solve_on(TetMesh& solvent, const SolventMeshSummary& mesh_summary, const std::string& mesh_path,
                            const ElectrostaticPotential& potential, const SmoluchowskiParameters& parameters,
                            MPI_Comm communicator) {
  Triangulation<3> serial_mesh;
  create_triangulation(solvent, serial_mesh);
  check_boundary_ids(serial_mesh, mesh_path, mesh_summary);
  check_potential_covers_patches(serial_mesh, potential, parameters);

  BoundaryGeometry geometry = analyse_boundaries(serial_mesh);
  if (!parameters.curve_spherical_boundaries) geometry.spheres.clear();
  attach_spherical_manifolds(serial_mesh, geometry);
  const std::map<int, CurvedBoundary> spheres = curved_boundaries(geometry);

  SmoluchowskiResult result;
  result.outer_radius_A = geometry.outer_radius;
  result.dropped_cavity_tetrahedra = mesh_summary.dropped_cavity_tetrahedra;
  result.outer_boundary_is_sphere = geometry.outer_is_sphere;
  for (const auto& [id, sphere] : geometry.spheres) result.curved_boundaries.push_back(int(id));
  result.mpi_ranks = Utilities::MPI::n_mpi_processes(communicator);
  result.potential = parameters.ligand_charge == 0.0 ? "none (uncharged ligand)" : potential.describe();
  result.quadrature_note =
      "beta*W interpolated from its values at the nodes of the degree-" + std::to_string(parameters.degree) +
      " elements; e^(-beta*W) integrated with the Gauss simplex rule of " + std::to_string(parameters.degree + 2) +
      " points per direction, on 8 sub-tetrahedra where beta*W varies by more than 1 over a cell and on 64 where by more than 4";

  for (unsigned level = 0; level <= parameters.refinements; ++level) {
    auto start = std::chrono::steady_clock::now();
    // Not refine_global: see mesher/tetmesh/uniform_refinement.hpp.
    if (level > 0) {
      solvent = refine_uniformly(solvent, spheres);
      serial_mesh.clear();
      create_triangulation(solvent, serial_mesh);
      attach_spherical_manifolds(serial_mesh, geometry);
    }
    const double refine_seconds = seconds_since(start);
    start = std::chrono::steady_clock::now();
    SmoluchowskiProblem problem(serial_mesh, geometry, potential, parameters, communicator);
    const double distribute_seconds = seconds_since(start);
    const bool finest = level == parameters.refinements;
    result.levels.push_back(problem.run(level, finest && !parameters.output_prefix.empty()));
    result.levels.back().timings_s["refine"] = refine_seconds;
    result.levels.back().timings_s["distribute_and_map"] = distribute_seconds;
    if (finest) result.refined_quadrature_cells = problem.refined_quadrature_cells();
    add_sealed_faces(result.levels.back(), mesh_summary, parameters);
  }
  return result;
}

}  // namespace

SmoluchowskiResult solve_smoluchowski(const std::string& mesh_path, const ElectrostaticPotential& potential,
                                      const SmoluchowskiParameters& parameters, MPI_Comm communicator) {
  check_parameters(parameters);
  // Every rank reads the whole mesh, so every rank takes the same decisions.
  TetMesh solvent;
  const SolventMeshSummary summary = read_solvent_mesh(mesh_path, solvent);
  return solve_on(solvent, summary, mesh_path, potential, parameters, communicator);
}

SmoluchowskiResult solve_smoluchowski(const TaggedTetrahedra& mesh, const std::string& name,
                                      const ElectrostaticPotential& potential, const SmoluchowskiParameters& parameters,
                                      MPI_Comm communicator) {
  check_parameters(parameters);
  TetMesh solvent;
  const SolventMeshSummary summary = solvent_region(mesh, name, solvent);
  return solve_on(solvent, summary, name, potential, parameters, communicator);
}

struct MpiEnvironment::Impl {
  int argc = 1;
  char name[8] = "molmesh";
  char* argv_storage[2] = {name, nullptr};
  char** argv = argv_storage;
  std::unique_ptr<Utilities::MPI::MPI_InitFinalize> mpi;
};

MpiEnvironment::MpiEnvironment() : impl_(new Impl) {
  int initialised = 0;
  MPI_Initialized(&initialised);
  if (!initialised) impl_->mpi = std::make_unique<Utilities::MPI::MPI_InitFinalize>(impl_->argc, impl_->argv, 1);
}

MpiEnvironment::~MpiEnvironment() { delete impl_; }

unsigned MpiEnvironment::rank() { return Utilities::MPI::this_mpi_process(MPI_COMM_WORLD); }
unsigned MpiEnvironment::size() { return Utilities::MPI::n_mpi_processes(MPI_COMM_WORLD); }

}  // namespace molmesh

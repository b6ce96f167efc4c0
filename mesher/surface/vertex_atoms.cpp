#include "mesher/surface/vertex_atoms.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "mesher/core/parallel.hpp"
#include "mesher/volume/atom_cell_index.hpp"

namespace molmesh {

std::vector<std::size_t> owning_atoms(const Molecule& molecule, const std::vector<Eigen::Vector3d>& points,
                                      int threads) {
  const std::vector<std::size_t> atoms = atoms_with_volume(molecule);
  std::vector<Eigen::Vector3d> centers;
  double max_radius = 0.0;
  for (std::size_t n : atoms) {
    centers.push_back(molecule.atoms[n].position);
    max_radius = std::max(max_radius, molecule.atoms[n].radius);
  }
  const AtomCellIndex index(centers, std::max(2.0, 2.0 * max_radius));
  const auto& order = index.order();

  std::vector<std::size_t> owner(points.size());
  parallel_for_chunks(points.size(), 1024, threads, [&](std::size_t begin, std::size_t end) {
    for (std::size_t p = begin; p < end; ++p) {
      const Eigen::Vector3d& x = points[p];
      double best = std::numeric_limits<double>::infinity();
      std::size_t best_atom = 0;
      // An atom at distance D has power distance at least D^2 - r_max^2: widen the search
      // until no atom outside it can beat the best found.
      for (double reach = 2.0 * max_radius + 2.0;; reach *= 2.0) {
        index.for_each_candidate(x, reach, [&](std::uint32_t slot) {
          const std::size_t atom = atoms[order[slot]];
          const double power = (x - molecule.atoms[atom].position).squaredNorm() -
                               molecule.atoms[atom].radius * molecule.atoms[atom].radius;
          if (power < best || (power == best && atom < best_atom)) {
            best = power;
            best_atom = atom;
          }
        });
        if (best <= reach * reach - max_radius * max_radius) break;
      }
      owner[p] = best_atom;
    }
  });
  return owner;
}

}  // namespace molmesh

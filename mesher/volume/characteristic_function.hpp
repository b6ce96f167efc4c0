#pragma once
// The characteristic function of paper eq. 1: f(x) = 1 inside some inflated atom
// |x - x_i| < r_i + sigma, 0 elsewhere, contoured at 0.5. With sigma = 0 it bounds the van der
// Waals volume; with the solvent probe radius it bounds the solvent-accessible volume.
//
// f is piecewise constant, so its gradient is zero wherever it exists. Geometry (edge crossings,
// normals, projection) uses the signed distance to the union of inflated balls instead, whose
// zero set is the same surface: signed_distance(x) = min_i (|x - x_i| - (r_i + sigma)). It is the
// exact Euclidean distance outside the union and negative inside.
//
// Atoms of radius 0 are left out, as in the Gaussian model: they carry charge but no volume.

#include <vector>

#include "mesher/molecule/molecule.hpp"
#include "mesher/volume/atom_cell_index.hpp"
#include "mesher/volume/implicit_model.hpp"

namespace molmesh {

class CharacteristicFunction final : public ImplicitModel {
 public:
  CharacteristicFunction(const Molecule& molecule, double probe_radius);

  double isovalue() const override { return 0.5; }
  double value(const Eigen::Vector3d& x) const override;
  // The gradient of f is zero almost everywhere; use signed_distance for geometry.
  double value_and_gradient(const Eigen::Vector3d& x, Eigen::Vector3d& gradient) const override;
  void sample_planes(const GridSpec& grid, std::size_t i_begin, std::size_t i_end, std::vector<double>& planes,
                     int threads) const override;
  Box bounding_box() const override;
  double level(const Eigen::Vector3d& x, Eigen::Vector3d& gradient) const override {
    const double distance = signed_distance(x, &gradient);
    gradient = -gradient;
    return -distance;
  }

  // min_i (|x - x_i| - (r_i + sigma)) and its gradient (unit vector from the nearest ball's centre).
  double signed_distance(const Eigen::Vector3d& x, Eigen::Vector3d* gradient = nullptr) const;

  double probe_radius() const { return probe_radius_; }
  std::size_t modelled_atom_count() const { return center_.size(); }
  std::size_t molecule_index(std::size_t slot) const { return molecule_index_[slot]; }

 private:
  std::vector<Eigen::Vector3d> center_;  // slot order
  std::vector<double> inflated_radius_;  // r_i + sigma
  std::vector<std::size_t> molecule_index_;
  AtomCellIndex index_;
  double probe_radius_ = 0.0;
  double max_inflated_radius_ = 0.0;
};

}  // namespace molmesh

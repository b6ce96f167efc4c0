#pragma once
// The Gaussian density map of paper section 3,
//
//   G(x) = sum_i exp(c_i (|x - x_i|^2 - r_i^2)),   molecule = { G >= 1 },
//
// with either one decay constant for all atoms, c_i = C (eq. 5), or one blobbiness,
// c_i = B / r_i^2 (eq. 3). Each atom's term equals 1 on its own van der Waals sphere.
//
// Cutoff. A term is dropped where it is below eps, i.e. beyond r_c,i = sqrt(r_i^2 + ln(eps)/c_i).
// eps is chosen so that the dropped terms sum to at most the requested tolerance at EVERY point:
// an atom dropped at distance d in [r_c,i + k*D, r_c,i + (k+1)*D) contributes at most
// eps * exp(-|c|_min (2 r_c,min k D + (k D)^2)), and at most n_cell * (floor(2R/s) + 2)^3 atoms
// lie within R = r_c,max + (k+1) D of any point (n_cell = most atoms in one index cell of side s).
// Summing over k gives the bound reported by cutoff_error_bound().
//
// Atoms of radius 0 (PQR hydrogens) carry charge but no volume: they are left out of the model.

#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "mesher/molecule/molecule.hpp"
#include "mesher/volume/atom_cell_index.hpp"
#include "mesher/volume/implicit_model.hpp"

namespace molmesh {

class GaussianDensity final : public ImplicitModel {
 public:
  // eq. 5: c_i = decay (C < 0). `tolerance` bounds |G_cutoff - G| everywhere.
  static GaussianDensity with_decay(const Molecule& molecule, double decay,
                                    double tolerance = 1e-6);
  // eq. 3: c_i = blobbiness / r_i^2 (B < 0).
  static GaussianDensity with_blobbiness(const Molecule& molecule, double blobbiness,
                                         double tolerance = 1e-6);

  double isovalue() const override { return 1.0; }
  double value(const Eigen::Vector3d& x) const override;
  double value_and_gradient(const Eigen::Vector3d& x, Eigen::Vector3d& gradient) const override;
  void sample_planes(const GridSpec& grid, std::size_t i_begin, std::size_t i_end, std::vector<double>& planes,
                     int threads) const override;
  Box bounding_box() const override;
  double level(const Eigen::Vector3d& x, Eigen::Vector3d& gradient) const override {
    return value_and_gradient(x, gradient) - 1.0;
  }

  // Value and the three gradient components on a grid, in one pass.
  std::array<ScalarGrid, 4> sample_with_gradient(const GridSpec& grid, int threads) const;

  // G summed over every atom with no cutoff: the reference for tests, O(N) per point.
  double value_without_cutoff(const Eigen::Vector3d& x) const;

  double cutoff_error_bound() const { return error_bound_; }   // >= |G_cutoff - G| anywhere
  double dropped_term_threshold() const { return eps_; }      // eps above
  double max_cutoff_radius() const { return max_cutoff_; }    // Å
  std::size_t modelled_atom_count() const { return center_.size(); }

  // Index, in the source molecule, of the atom at model slot `slot`.
  std::size_t molecule_index(std::size_t slot) const { return molecule_index_[slot]; }
  const AtomCellIndex& index() const { return index_; }
  const Eigen::Vector3d& center(std::size_t slot) const { return center_[slot]; }
  double radius(std::size_t slot) const { return std::sqrt(radius2_[slot]); }
  double cutoff_radius(std::size_t slot) const { return std::sqrt(cutoff2_[slot]); }

 private:
  GaussianDensity(const Molecule& molecule, bool uniform_blobbiness, double parameter,
                  double tolerance);
  void choose_cutoff(double tolerance);
  template <bool with_gradient>
  void accumulate_planes(const GridSpec& grid, std::size_t i_begin, std::size_t i_end, std::size_t out_first_plane,
                         std::array<double*, 4> out) const;

  // Per-atom data in index slot order.
  std::vector<Eigen::Vector3d> center_;
  std::vector<double> radius2_;
  std::vector<double> decay_;        // c_i < 0
  std::vector<double> prefactor_;    // exp(-c_i r_i^2), so a term is prefactor * exp(c_i d^2)
  std::vector<double> cutoff2_;      // r_c,i^2
  std::vector<std::size_t> molecule_index_;
  AtomCellIndex index_;
  // Slots sorted by x, for grid sampling plane by plane.
  std::vector<std::uint32_t> by_x_;
  std::vector<double> sorted_x_;

  double eps_ = 0.0;
  double error_bound_ = 0.0;
  double max_cutoff_ = 0.0;
};

}  // namespace molmesh

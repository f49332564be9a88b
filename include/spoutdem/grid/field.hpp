// A scalar field on a block of the staggered grid (cell centres, or the faces of one family),
// stored with two ghost layers on every side so that boundary conditions are ghost values and
// the second-order stencils (TVD convection) never leave the array. Values in SI units of
// whatever the field holds (eps_f -, p Pa, u m/s, beta kg/(m^3 s)).
#pragma once

#include <array>
#include <cstddef>
#include <vector>

namespace spoutdem::grid {

class Field {
 public:
  static constexpr int ghosts = 2;

  Field() = default;
  /// interior: points per axis (cells: n; faces of family d: n_d + 1 along d, n elsewhere).
  explicit Field(std::array<int, 3> interior, double value = 0.0);

  const std::array<int, 3>& interior() const { return interior_; }
  /// Flat index of point (i, j, k); each index may run from -ghosts to interior + ghosts - 1.
  std::size_t index(int i, int j, int k) const {
    return static_cast<std::size_t>((i + ghosts) +
                                    extent_[0] * ((j + ghosts) + extent_[1] * (k + ghosts)));
  }
  std::size_t index(const std::array<int, 3>& ijk) const { return index(ijk[0], ijk[1], ijk[2]); }
  /// Flat distance between neighbours along axis a.
  std::ptrdiff_t stride(int a) const { return stride_[a]; }

  double& operator()(int i, int j, int k) { return data_[index(i, j, k)]; }
  double operator()(int i, int j, int k) const { return data_[index(i, j, k)]; }
  double& operator[](std::size_t flat) { return data_[flat]; }
  double operator[](std::size_t flat) const { return data_[flat]; }

  void fill(double value);
  std::vector<double>& data() { return data_; }
  const std::vector<double>& data() const { return data_; }

 private:
  std::array<int, 3> interior_ = {0, 0, 0};
  std::array<int, 3> extent_ = {0, 0, 0};
  std::array<std::ptrdiff_t, 3> stride_ = {0, 0, 0};
  std::vector<double> data_;
};

/// One field per staggered face family: [0] on x-faces, [1] on y-faces, [2] on z-faces.
using FaceFields = std::array<Field, 3>;

}  // namespace spoutdem::grid

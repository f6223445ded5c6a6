/// \file neighbor_list.hpp
/// \brief Cell-list neighbour search over owned + ghost particles, stored as CSR rows for owned ones.
///
/// Built once per step after the halo. Row i (owned) lists every j != i (owned or ghost) with
/// |r_j - r_i| < radius at build time. Operators with a smaller radius filter by distance.
/// Buffers are kept between builds, so a step allocates only when the particle count grows.
/// Not collective.
#pragma once
#include <cpm/core/types.hpp>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace cpm::neighbors {

class NeighborList {
public:
  /// rowless (n_owned entries, or null): owned particles whose row is left empty, because no
  /// operator ever reads it (the dummies); they are still listed in other particles' rows.
  void build(const std::vector<Real> &x, const std::vector<Real> &y, std::size_t n_owned, std::size_t n_total, Real radius,
             const std::uint8_t *rowless = nullptr);
  std::size_t begin(std::size_t i) const { return m_offset[i]; }
  std::size_t end(std::size_t i) const { return m_offset[i + 1]; }
  std::size_t size() const { return m_index.size(); }
  std::size_t operator[](std::size_t k) const { return m_index[k]; }
  const std::vector<std::size_t> &offsets() const { return m_offset; }
  Real radius() const { return m_radius; }
  /// Owned particles in cell order (x-major; within a cell in their present order), for
  /// locality and PPE bandwidth. Overwrites the list's cell buffers (build() remakes them); the
  /// rows are untouched.
  void cell_order(const std::vector<Real> &x, const std::vector<Real> &y, std::size_t n, Real cell, std::vector<std::size_t> &perm);

private:
  Real m_radius = 0;
  std::vector<std::size_t> m_offset, m_cell_start;
  std::vector<std::uint32_t> m_cell_of;    ///< cell of each particle
  std::vector<std::uint32_t> m_cell_items; ///< particle indices by cell
  std::vector<Real> m_cell_x, m_cell_y;    ///< their coordinates, in the same order
  std::vector<std::uint32_t> m_index; ///< 4 bytes per entry: ~30 entries per particle dominate the list's memory
};

} // namespace cpm::neighbors

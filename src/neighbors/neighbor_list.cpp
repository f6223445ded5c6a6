/// \file neighbor_list.cpp
/// \brief Counting-sort cell list (cell = search radius) and CSR neighbour rows.
#include <cpm/core/buffers.hpp>
#include <cpm/neighbors/neighbor_list.hpp>
#include <algorithm>
#include <cmath>

namespace cpm::neighbors {

namespace {
struct Grid {
  Real x0, y0, inv;
  long nx, ny;
  long cx(Real x) const { return std::clamp((long)std::floor((x - x0) * inv), 0L, nx - 1); }
  long cy(Real y) const { return std::clamp((long)std::floor((y - y0) * inv), 0L, ny - 1); }
};

Grid make_grid(const std::vector<Real> &x, const std::vector<Real> &y, std::size_t n, Real cell)
{
  Real xmin = 0, xmax = 0, ymin = 0, ymax = 0;
  if (n) {
    auto [a, b] = std::minmax_element(x.begin(), x.begin() + n);
    auto [c, d] = std::minmax_element(y.begin(), y.begin() + n);
    xmin = *a, xmax = *b, ymin = *c, ymax = *d;
  }
  Grid g{xmin, ymin, 1.0 / cell, 1, 1};
  g.nx = std::max(1L, (long)std::floor((xmax - xmin) / cell) + 1);
  g.ny = std::max(1L, (long)std::floor((ymax - ymin) / cell) + 1);
  return g;
}
/// Each particle's cell, and where each cell's run starts in cell order (start[c] .. start[c + 1]).
void bin(const Grid &g, const std::vector<Real> &x, const std::vector<Real> &y, std::size_t n, std::vector<std::uint32_t> &cell_of,
         std::vector<std::size_t> &start)
{
  const std::size_t ncell = (std::size_t)(g.nx * g.ny);
  start.assign(ncell + 1, 0);
  cell_of.resize(n);
  for (std::size_t j = 0; j < n; ++j) {
    cell_of[j] = (std::uint32_t)(g.cx(x[j]) * g.ny + g.cy(y[j]));
    ++start[cell_of[j] + 1];
  }
  for (std::size_t c = 0; c < ncell; ++c) start[c + 1] += start[c];
}
} // namespace

void NeighborList::cell_order(const std::vector<Real> &x, const std::vector<Real> &y, std::size_t n, Real cell, std::vector<std::size_t> &perm)
{
  // a counting sort by cell: stable, so the same order as a stable sort by cell key, in linear
  // time and without allocating once the buffers have grown
  bin(make_grid(x, y, n, cell), x, y, n, m_cell_of, m_cell_start);
  perm.resize(n);
  for (std::size_t i = 0; i < n; ++i) perm[m_cell_start[m_cell_of[i]]++] = i;
  release(m_cell_of);
}

void NeighborList::build(const std::vector<Real> &x, const std::vector<Real> &y, std::size_t n_owned, std::size_t n_total, Real radius,
                         const std::uint8_t *rowless)
{
  m_radius = radius;
  const Grid g = make_grid(x, y, n_total, radius);
  bin(g, x, y, n_total, m_cell_of, m_cell_start);
  // the particles by cell, with their coordinates alongside: the search below reads them
  // sequentially, not through the index
  m_cell_items.resize(n_total), m_cell_x.resize(n_total), m_cell_y.resize(n_total);
  {
    std::vector<std::size_t> &fill = m_offset; // reuse as a cursor before the CSR pass
    fill.assign(m_cell_start.begin(), m_cell_start.end() - 1);
    for (std::size_t j = 0; j < n_total; ++j) {
      const std::size_t at = fill[m_cell_of[j]]++;
      m_cell_items[at] = (std::uint32_t)j, m_cell_x[at] = x[j], m_cell_y[at] = y[j];
    }
  }
  const Real r2 = radius * radius;
  // particle i's 3x3 cells: columns ax0..ax1, each one contiguous run of cells ay0..ay1 in
  // cell order, so a column's candidates are the items [first(ax), last(ax))
  struct Window {
    long ax0, ax1, ay0, ay1;
  };
  const auto window_of = [&](std::size_t i) {
    const long cx = g.cx(x[i]), cy = g.cy(y[i]);
    return Window{std::max(0L, cx - 1), std::min(g.nx - 1, cx + 1), std::max(0L, cy - 1), std::min(g.ny - 1, cy + 1)};
  };
  const auto first = [&](const Window &w, long ax) { return m_cell_start[(std::size_t)(ax * g.ny + w.ay0)]; };
  const auto last = [&](const Window &w, long ax) { return m_cell_start[(std::size_t)(ax * g.ny + w.ay1) + 1]; };
  const auto candidates_in = [&](const Window &w) {
    std::size_t c = 0;
    for (long ax = w.ax0; ax <= w.ax1; ++ax) c += last(w, ax) - first(w, ax);
    return c;
  };
  // capacity for every candidate (about three times the entries kept) before the first row, so
  // that the list never grows by copying, which held two lists at once and set the first step's
  // peak memory; only the part written below becomes resident
  std::size_t bound = 4096;
  for (std::size_t i = 0; i < n_owned; ++i)
    if (!rowless || !rowless[i]) bound += candidates_in(window_of(i));
  reserve_fresh(m_index, bound);
  m_offset.assign(n_owned + 1, 0);
  std::size_t n = 0; // entries so far; m_index is kept longer than that, and cut to it at the end
  for (std::size_t i = 0; i < n_owned; ++i) {
    if (rowless && rowless[i]) {
      m_offset[i + 1] = n;
      continue;
    }
    const Window w = window_of(i);
    const Real xi = x[i], yi = y[i];
    const std::size_t candidates = candidates_in(w);
    // the size is grown a few thousand entries at a time, within the capacity above
    if (m_index.size() < n + candidates) m_index.resize(n + candidates + 4096);
    std::uint32_t *out = m_index.data();
    // Every candidate is written and kept only if within reach: about a third of them are, in
    // no pattern a branch predictor can follow (measured: the search 2.5x faster without the
    // branch).
    for (long ax = w.ax0; ax <= w.ax1; ++ax) {
      const std::size_t k1 = last(w, ax);
      for (std::size_t k = first(w, ax); k < k1; ++k) {
        const Real dx = m_cell_x[k] - xi, dy = m_cell_y[k] - yi;
        out[n] = m_cell_items[k];
        n += (dx * dx + dy * dy < r2) & (m_cell_items[k] != i);
      }
    }
    m_offset[i + 1] = n;
  }
  m_index.resize(n);
  // the cells and the cell-sorted copies (24 bytes a particle and ghost) are rebuilt at every call: given back
  // now instead of held through the step's memory peak, the PPE solve, whose blocks can then
  // take their place in the heap
  release(m_cell_of), release(m_cell_items), release(m_cell_x), release(m_cell_y);
}

} // namespace cpm::neighbors

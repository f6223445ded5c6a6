/// \file probe_set.hpp
/// \brief Probes sampled during the run. Each probe gives named quantities `<probe>.<quantity>`,
/// the columns of timeseries.csv, and scalar outcomes (peaks, finals, ratios) for summary.json.
///
/// Types and columns (sign conventions in docs/seawall.md):
///   front .x, column_height .h, kinetic_energy .ke, volume .volume (the dam-break set);
///   gauge .eta (surface above still water) and .depth (above the local bed; 0 when dry);
///   pressure .p and .pdyn = p - p(0), p(0) the first sample (the still state as resolved);
///   force .FH .FV (dynamic: minus the first sample) and .FH_total .FV_total, by the water on the
///     face, +x landward, +z up;
///   overtopping .volume (net volume that crossed the line, counted particle by particle each
///     step), .discharge, .landward (volume now landward), .removed (volume removed landward),
///     .ke (sum 0.5 m v^2 landward) and .ke_density (its mean 0.5 rho v^2);
///   runup .z (bed elevation at the most landward wet point, above still water) and .x;
///   surface_mode .amplitude and .level: the least-squares fit of the free-surface particles'
///     heights by sum_m c_m cos(m pi (x - x_min) / L), m = 0 .. max(4, 2 n), L = x_max - x_min:
///     .amplitude = c_n (the standing wave n of a tank between x_min and x_max), .level = c_0.
/// sample() is collective (global reductions); the values are the same on every rank.
#pragma once
#include <cpm/case/case_spec.hpp>
#include <cpm/time/integrator.hpp>
#include <array>
#include <string>
#include <utility>
#include <vector>

namespace cpm::probes {

/// The surface height of a gauge from the highest particle of each l0-bin above the bed
/// (bin_top[k] < bed: empty): the top of the column connected to the bed, gaps of one bin
/// allowed. Returns false if the column is dry (nothing within 2 l0 of the bed).
bool gauge_surface(const std::vector<Real> &bin_top, Real bed, Real *surface);

/// Force per unit width by pressure on a wall, -integral p n ds, from samples along the face
/// (arc position s, pressure p, unit normal into the fluid), trapezoidal between samples.
void integrate_force(std::vector<std::array<Real, 4>> &samples_s_p_nx_ny, Real *fx, Real *fy);

/// Samples along a face (s, p, unused, nx, ny), p = NaN where the wall particle is dry: sorted by
/// s; dry samples become air (p = 0), except a face end under water next to two wet samples,
/// which takes their linear extrapolation (a concave corner's wall particle is flagged dry).
void fill_face_pressure(std::vector<std::array<Real, 5>> &samples);

/// A surface_mode probe's normal equations over modes 0..modes: the number of sums, their
/// accumulation over this rank's free-surface fluid particles, and (after the sum over ranks) the
/// solve for c_mode and c_0 (NaN with fewer than 2 (modes + 1) surface particles).
std::size_t mode_fit_size(int modes);
void accumulate_mode_fit(const particles::ParticleStore &ps, const casefile::ProbeSpec &p, int modes, Real *sums);
void solve_mode_fit(const Real *sums, int modes, int mode, Real *amplitude, Real *level);

/// Height of the lowest non-vertical wall segment under x (the bed of a general geometry).
Real lowest_wall_height(const std::vector<casefile::WallSpec> &walls, Real x);

class ProbeSet {
public:
  /// \brief From the case's probes list; registers crossing counters with the integrator. Not collective.
  void setup(const casefile::CaseSpec &spec, time::Integrator &integ);
  /// Column names, "<probe>.<quantity>", in sample order.
  const std::vector<std::string> &names() const { return m_names; }
  /// \brief Sample every probe at the integrator's current state into values(). Collective.
  PetscErrorCode sample(time::Integrator &integ, Real t);
  const std::vector<Real> &values() const { return m_values; }
  /// Peak and last values seen, per column, and when the peak happened.
  const std::vector<Real> &maxima() const { return m_max; }
  const std::vector<Real> &minima() const { return m_min; }
  const std::vector<Real> &time_of_max() const { return m_t_max; }
  const std::vector<Real> &initial() const { return m_first; }
  /// Named scalar results for summary.json beyond the per-column peaks: overtopping volume, KE,
  /// KE density at the KE peak and their ratios to the incident bulge (if bulge_volume > 0), run-up.
  std::vector<std::pair<std::string, Real>> outcomes(Real bulge_volume, Real bulge_ke) const;
  /// Everything sampling remembers between samples (values, peaks, references, rates), flat, for
  /// checkpoints; set_memory() puts it back into a ProbeSet set up from the same case and returns
  /// false if the layout does not match. Not collective.
  std::vector<Real> memory() const;
  bool set_memory(const std::vector<Real> &m);

private:
  struct Probe {
    casefile::ProbeSpec spec;
    std::size_t column = 0;  ///< first column
    std::size_t line = 0;    ///< overtopping: integrator line counter
    Real bed = 0;            ///< gauge: bed height
    Real ref = 0, ref2 = 0;  ///< pressure/force: reference for the dynamic part when there is no level
    Real last_volume = 0, last_t = 0;
    Real ke_peak = 0, ke_density_at_peak = 0; ///< overtopping
    std::vector<Real> face_s; ///< force: cumulative arc length at the face vertices
    int modes = 0;            ///< surface_mode: the highest mode fitted
    std::size_t fit = 0;      ///< surface_mode: its normal equations' offset in m_fit
  };
  std::vector<Probe> m_probes;
  std::vector<casefile::WallSpec> m_walls;
  std::vector<casefile::Point> m_profile;
  std::vector<std::string> m_names;
  std::vector<Real> m_values, m_max, m_min, m_first, m_t_max;
  Real m_l0 = 0, m_rho = 0, m_g = 9.81, m_top = 0;
  bool m_sampled = false;
  // scratch
  std::vector<Real> m_bins, m_mx, m_sums, m_fit;
  std::size_t m_nfit = 0; ///< the surface_mode probes' sums, all together
  std::vector<std::array<Real, 5>> m_face_local, m_face_all;
};

} // namespace cpm::probes

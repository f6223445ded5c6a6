/// \file probe_set.hpp
/// \brief Probes sampled during the run: surge front, water-column height, point pressure,
/// kinetic energy and fluid volume. Each probe gives named quantities `<probe>.<quantity>`, the
/// columns of timeseries.csv, and scalar outcomes (peak, final) for summary.json.
///
/// sample() is collective (global reductions); the values are the same on every rank.
#pragma once
#include <cpm/case/case_spec.hpp>
#include <cpm/time/integrator.hpp>
#include <string>
#include <vector>

namespace cpm::probes {

class ProbeSet {
public:
  /// \brief From the case's probes list. Not collective.
  void setup(const casefile::CaseSpec &spec);
  /// Column names, "<probe>.<quantity>", in sample order.
  const std::vector<std::string> &names() const { return m_names; }
  /// \brief Sample every probe at the integrator's current state into values(). Collective.
  PetscErrorCode sample(time::Integrator &integ, Real t);
  const std::vector<Real> &values() const { return m_values; }
  /// Peak and last values seen, per column.
  const std::vector<Real> &maxima() const { return m_max; }
  const std::vector<Real> &minima() const { return m_min; }
  const std::vector<Real> &initial() const { return m_first; }

private:
  std::vector<casefile::ProbeSpec> m_probes;
  std::vector<std::string> m_names;
  std::vector<Real> m_values, m_max, m_min, m_first;
  Real m_l0 = 0, m_rho = 0;
  bool m_sampled = false;
};

} // namespace cpm::probes

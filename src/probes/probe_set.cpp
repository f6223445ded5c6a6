/// \file probe_set.cpp
/// \brief Probe evaluation: one max and one sum reduction for the scalar probes, a bin reduction
/// for the gauges, and a small gather of wall samples per force probe.
#include <cpm/case/flume_geometry.hpp>
#include <cpm/core/events.hpp>
#include <cpm/probes/probe_set.hpp>
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

namespace cpm::probes {

using casefile::ProbeSpec;
using Type = casefile::ProbeSpec::Type;

namespace {
constexpr Real kLowest = -std::numeric_limits<Real>::max();

/// Arc position of (x, y) projected on the polyline, and its distance to it.
Real project(const std::vector<casefile::Point> &pts, const std::vector<Real> &cum, Real x, Real y, Real *dist, std::size_t *seg = nullptr)
{
  Real best = std::numeric_limits<Real>::max(), s_best = 0;
  if (seg) *seg = 0;
  for (std::size_t k = 0; k + 1 < pts.size(); ++k) {
    const Real ax = pts[k][0], ay = pts[k][1], dx = pts[k + 1][0] - ax, dy = pts[k + 1][1] - ay, L2 = dx * dx + dy * dy;
    const Real t = std::clamp(L2 > 0 ? ((x - ax) * dx + (y - ay) * dy) / L2 : 0.0, 0.0, 1.0);
    const Real d = std::hypot(x - ax - t * dx, y - ay - t * dy);
    if (d < best - 1e-12 * (1 + d)) {
      best = d, s_best = cum[k] + t * std::sqrt(L2);
      if (seg) *seg = k;
    }
  }
  *dist = best;
  return s_best;
}
} // namespace

bool gauge_surface(const std::vector<Real> &bin_top, Real bed, Real *surface)
{
  std::size_t k = 0;
  const std::size_t n = bin_top.size();
  auto occupied = [&](std::size_t i) { return i < n && bin_top[i] > kLowest; };
  // the column must start within 2 l0 of the bed (bins 0..2)
  while (k < n && k <= 2 && !occupied(k)) ++k;
  if (k > 2 || !occupied(k)) {
    *surface = bed;
    return false;
  }
  std::size_t top = k;
  for (std::size_t i = k + 1; i < n; ++i) {
    if (occupied(i)) top = i;
    else if (!occupied(i + 1)) break; // two empty bins: the rest is spray
  }
  *surface = bin_top[top];
  return true;
}

void fill_face_pressure(std::vector<std::array<Real, 5>> &sp)
{
  // A wall particle in a concave corner sees too few fluid particles to count as wet, so the end
  // of a face that meets the floor reads p = 0 under water (a 90 degree tank corner did: -4% of
  // the hydrostatic force at l0/h = 0.04). A dry sample at the end of a face whose two neighbours
  // are wet takes their linear extrapolation, clamped at 0; every other dry sample is air, p = 0.
  std::sort(sp.begin(), sp.end(), [](const auto &a, const auto &b) { return a[0] < b[0]; });
  const std::size_t n = sp.size();
  auto dry = [&](std::size_t k) { return std::isnan(sp[k][1]); };
  std::vector<Real> fixed(n);
  for (std::size_t k = 0; k < n; ++k) {
    fixed[k] = dry(k) ? 0.0 : sp[k][1];
    if (!dry(k) || n < 3 || (k != 0 && k + 1 != n)) continue;
    const std::size_t a = k == 0 ? 1 : n - 2, b = k == 0 ? 2 : n - 3;
    if (dry(a) || dry(b) || sp[a][0] == sp[b][0]) continue;
    fixed[k] = std::max(Real(0), sp[a][1] + (sp[a][1] - sp[b][1]) * (sp[k][0] - sp[a][0]) / (sp[a][0] - sp[b][0]));
  }
  for (std::size_t k = 0; k < n; ++k) sp[k][1] = fixed[k];
}

void integrate_force(std::vector<std::array<Real, 4>> &sp, Real *fx, Real *fy)
{
  std::sort(sp.begin(), sp.end(), [](const auto &a, const auto &b) { return a[0] < b[0]; });
  *fx = *fy = 0;
  for (std::size_t k = 0; k + 1 < sp.size(); ++k) {
    const Real ds = sp[k + 1][0] - sp[k][0];
    // the water pushes the wall against its normal (which points into the water)
    *fx -= 0.5 * ds * (sp[k][1] * sp[k][2] + sp[k + 1][1] * sp[k + 1][2]);
    *fy -= 0.5 * ds * (sp[k][1] * sp[k][3] + sp[k + 1][1] * sp[k + 1][3]);
  }
}

std::size_t mode_fit_size(int modes) { return (std::size_t)(modes + 1) * (modes + 2) / 2 + (modes + 1) + 1; }

void accumulate_mode_fit(const particles::ParticleStore &ps, const casefile::ProbeSpec &p, int modes, Real *sums)
{
  // normal equations of y = sum_m c_m cos(m pi xi) over the free-surface fluid particles: the
  // Gram matrix's upper triangle, then the right-hand side, then the particle count
  const int nb = modes + 1;
  Real b[2 * casefile::ProbeSpec::max_mode + 1]; // modes <= max(4, 2 n), n <= max_mode
  Real *rhs = sums + nb * (nb + 1) / 2;
  const Real len = p.x_max - p.x_min;
  for (std::size_t i = 0; i < ps.n_owned; ++i) {
    if ((Kind)ps.kind[i] != Kind::fluid || !ps.free_surface[i] || ps.x[i] < p.x_min || ps.x[i] > p.x_max) continue;
    const Real xi = (ps.x[i] - p.x_min) / len;
    for (int m = 0; m < nb; ++m) b[m] = std::cos(m * M_PI * xi);
    for (int r = 0, k = 0; r < nb; ++r)
      for (int c = r; c < nb; ++c, ++k) sums[k] += b[r] * b[c];
    for (int m = 0; m < nb; ++m) rhs[m] += b[m] * ps.y[i];
    rhs[nb] += 1;
  }
}

void solve_mode_fit(const Real *sums, int modes, int mode, Real *amplitude, Real *level)
{
  const int nb = modes + 1;
  const Real *rhs = sums + nb * (nb + 1) / 2;
  *amplitude = *level = std::numeric_limits<Real>::quiet_NaN();
  if (rhs[nb] < 2 * nb) return; // too few surface particles to tell the modes apart
  Eigen::MatrixXd G(nb, nb);
  Eigen::VectorXd r(nb);
  for (int i = 0, k = 0; i < nb; ++i)
    for (int j = i; j < nb; ++j, ++k) G(i, j) = G(j, i) = sums[k];
  for (int m = 0; m < nb; ++m) r[m] = rhs[m];
  const Eigen::VectorXd c = G.ldlt().solve(r);
  *amplitude = c[mode], *level = c[0];
}

Real lowest_wall_height(const std::vector<casefile::WallSpec> &walls, Real x)
{
  Real z = std::numeric_limits<Real>::max();
  for (const auto &w : walls)
    for (std::size_t k = 0; k + 1 < w.points.size(); ++k) {
      const Real ax = w.points[k][0], bx = w.points[k + 1][0];
      if (ax == bx || x < std::min(ax, bx) || x > std::max(ax, bx)) continue;
      z = std::min(z, w.points[k][1] + (w.points[k + 1][1] - w.points[k][1]) * (x - ax) / (bx - ax));
    }
  return z == std::numeric_limits<Real>::max() ? 0.0 : z;
}

void ProbeSet::setup(const casefile::CaseSpec &spec, time::Integrator &integ)
{
  m_l0 = spec.resolution.l0;
  m_rho = spec.fluid.density;
  m_g = std::hypot(spec.fluid.gravity[0], spec.fluid.gravity[1]);
  m_top = spec.geometry.domain_hi[1];
  m_walls = spec.geometry.walls;
  m_profile = spec.flume.profile;
  m_names.clear();
  m_probes.clear();
  m_nfit = 0;
  for (const auto &ps : spec.probes) {
    Probe p;
    p.spec = ps;
    p.column = m_names.size();
    auto add = [&](std::initializer_list<const char *> qs) {
      for (const char *q : qs) m_names.push_back(ps.name + "." + q);
    };
    switch (ps.type) {
    case Type::front: add({"x"}); break;
    case Type::column_height: add({"h"}); break;
    case Type::pressure: add({"p", "pdyn"}); break;
    case Type::kinetic_energy: add({"ke"}); break;
    case Type::volume: add({"volume"}); break;
    case Type::gauge:
      add({"eta", "depth"});
      p.bed = m_profile.empty() ? lowest_wall_height(m_walls, ps.x) : casefile::profile_height(m_profile, ps.x);
      break;
    case Type::force: {
      add({"FH", "FV", "FH_total", "FV_total"});
      p.face_s.assign(1, 0.0);
      for (std::size_t k = 0; k + 1 < ps.points.size(); ++k)
        p.face_s.push_back(p.face_s.back() + std::hypot(ps.points[k + 1][0] - ps.points[k][0], ps.points[k + 1][1] - ps.points[k][1]));
      break;
    }
    case Type::overtopping:
      add({"volume", "discharge", "landward", "removed", "ke", "ke_density"});
      p.line = integ.add_line_counter(ps.x);
      break;
    case Type::runup: add({"z", "x"}); break;
    case Type::surface_mode:
      add({"amplitude", "level"});
      p.modes = std::max(4, 2 * ps.mode);
      p.fit = m_nfit, m_nfit += mode_fit_size(p.modes);
      break;
    }
    m_probes.push_back(p);
  }
  m_values.assign(m_names.size(), 0.0);
}

PetscErrorCode ProbeSet::sample(time::Integrator &integ, Real t)
{
  const auto &ps = integ.particles;
  const auto &nl = integ.neighbor_list();
  const std::size_t np = m_probes.size();
  const Real l0 = m_l0, vol = l0 * l0;
  MPI_Comm comm = integ.comm();
  PetscFunctionBeginUser;
  PetscCall(PetscLogEventBegin(events::probes, 0, 0, 0, 0));
  // per probe: 2 maxima and 6 sums; the gauges' bins after them
  m_mx.assign(2 * np, kLowest);
  m_sums.assign(6 * np, 0.0);
  std::size_t nbins = 0;
  std::vector<std::size_t> bin0(np, 0), nb(np, 0);
  for (std::size_t q = 0; q < np; ++q)
    if (m_probes[q].spec.type == Type::gauge) {
      bin0[q] = nbins, nb[q] = (std::size_t)std::max(4.0, std::ceil((m_top - m_probes[q].bed) / l0) + 2);
      nbins += nb[q];
    }
  m_bins.assign(nbins, kLowest);
  m_fit.assign(m_nfit, 0.0);
  for (std::size_t q = 0; q < np; ++q) {
    const Probe &pr = m_probes[q];
    const ProbeSpec &p = pr.spec;
    Real *mx = &m_mx[2 * q], *sm = &m_sums[6 * q];
    switch (p.type) {
    case Type::front:
      for (std::size_t i = 0; i < ps.n_owned; ++i)
        if ((Kind)ps.kind[i] == Kind::fluid) mx[0] = std::max(mx[0], p.direction == ProbeSpec::Direction::plus_x ? ps.x[i] - p.origin : p.origin - ps.x[i]);
      break;
    case Type::column_height: {
      const Real w = p.width > 0 ? p.width : 2 * l0;
      for (std::size_t i = 0; i < ps.n_owned; ++i)
        if ((Kind)ps.kind[i] == Kind::fluid && std::fabs(ps.x[i] - p.x) <= 0.5 * w) mx[0] = std::max(mx[0], ps.y[i]);
      break;
    }
    case Type::pressure: {
      // on a face: the wall particles on it within l0, linear weights (the two neighbours of the
      // point); elsewhere a Shepard average over fluid and wet wall particles within 2 l0
      const bool wall_only = !p.face.empty();
      const Real re = wall_only ? l0 : 2 * l0;
      for (std::size_t i = 0; i < ps.n_owned; ++i) {
        const auto kind = (Kind)ps.kind[i];
        if (kind == Kind::dummy || (wall_only && kind != Kind::wall) || ps.body[i] != 0) continue;
        const Real r = std::hypot(ps.x[i] - p.point[0], ps.y[i] - p.point[1]);
        if (r >= re) continue;
        const Real w = wall_only ? 1.0 - r / re : re / std::max(r, 0.05 * l0) - 1.0;
        const Real pi = (kind == Kind::wall && ps.free_surface[i]) ? 0.0 : ps.p[i]; // a dry wall is air
        if (kind == Kind::wall && ps.free_surface[i] && !wall_only) continue;
        sm[0] += w * pi, sm[1] += w;
      }
      break;
    }
    case Type::kinetic_energy:
      for (std::size_t i = 0; i < ps.n_owned; ++i)
        if ((Kind)ps.kind[i] == Kind::fluid) sm[0] += 0.5 * m_rho * vol * (ps.u[i] * ps.u[i] + ps.v[i] * ps.v[i]);
      break;
    case Type::volume:
      for (std::size_t i = 0; i < ps.n_owned; ++i)
        if ((Kind)ps.kind[i] == Kind::fluid) sm[0] += vol;
      break;
    case Type::gauge: {
      Real *bins = &m_bins[bin0[q]];
      for (std::size_t i = 0; i < ps.n_owned; ++i) {
        if ((Kind)ps.kind[i] != Kind::fluid || std::fabs(ps.x[i] - p.x) > l0) continue;
        const long k = std::lround((ps.y[i] - pr.bed) / l0);
        if (k < 0 || k >= (long)nb[q]) continue;
        bins[k] = std::max(bins[k], ps.y[i]);
      }
      break;
    }
    case Type::force: break; // gathered below
    case Type::surface_mode: accumulate_mode_fit(ps, p, pr.modes, &m_fit[pr.fit]); break;
    case Type::overtopping: {
      sm[0] = (Real)integ.line_crossings(pr.line), sm[1] = (Real)integ.line_removed(pr.line);
      for (std::size_t i = 0; i < ps.n_owned; ++i) {
        if ((Kind)ps.kind[i] != Kind::fluid || !(ps.x[i] > p.x)) continue;
        sm[2] += 1.0, sm[3] += 0.5 * m_rho * vol * (ps.u[i] * ps.u[i] + ps.v[i] * ps.v[i]);
      }
      break;
    }
    case Type::runup: {
      // the most landward fluid particle touching the bed (within 1.5 l0) that is not alone
      for (std::size_t i = 0; i < ps.n_owned; ++i) {
        if ((Kind)ps.kind[i] != Kind::fluid || ps.x[i] < p.x_min || ps.x[i] > p.x_max) continue;
        const Real bed = m_profile.empty() ? lowest_wall_height(m_walls, ps.x[i]) : casefile::profile_height(m_profile, ps.x[i]);
        if (ps.y[i] - bed > 1.5 * l0) continue;
        bool company = false;
        for (std::size_t k = nl.begin(i); k < nl.end(i) && !company; ++k) {
          const std::size_t j = nl[k];
          company = (Kind)ps.kind[j] == Kind::fluid && j != i && std::hypot(ps.x[j] - ps.x[i], ps.y[j] - ps.y[i]) < 1.5 * l0;
        }
        if (!company) continue;
        if (bed > mx[0]) mx[0] = bed, mx[1] = ps.x[i];
      }
      break;
    }
    }
  }
  PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, m_mx.data(), (int)m_mx.size(), MPIU_REAL, MPI_MAX, comm));
  PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, m_sums.data(), (int)m_sums.size(), MPIU_REAL, MPI_SUM, comm));
  if (nbins) PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, m_bins.data(), (int)nbins, MPIU_REAL, MPI_MAX, comm));
  if (m_nfit) PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, m_fit.data(), (int)m_nfit, MPIU_REAL, MPI_SUM, comm));

  for (std::size_t q = 0; q < np; ++q) {
    Probe &pr = m_probes[q];
    const ProbeSpec &p = pr.spec;
    Real *v = &m_values[pr.column];
    const Real *mx = &m_mx[2 * q], *sm = &m_sums[6 * q];
    switch (p.type) {
    case Type::front:
    case Type::column_height: v[0] = mx[0] == kLowest ? 0.0 : mx[0]; break;
    case Type::pressure: {
      // p(0) is the first sample: the still state as this resolution holds it (a sensor under a
      // film thinner than l0 has no water on it at t = 0, so an analytic p(0) would be wrong there)
      v[0] = sm[1] > 0 ? sm[0] / sm[1] : 0.0;
      if (!m_sampled) pr.ref = v[0];
      v[1] = v[0] - pr.ref;
      break;
    }
    case Type::kinetic_energy:
    case Type::volume: v[0] = sm[0]; break;
    case Type::gauge: {
      Real surface;
      const bool wet = gauge_surface(std::vector<Real>(m_bins.begin() + bin0[q], m_bins.begin() + bin0[q] + nb[q]), pr.bed, &surface);
      v[0] = surface - (p.has_level ? p.level : 0.0);
      v[1] = wet ? surface - pr.bed : 0.0;
      break;
    }
    case Type::force: {
      // wall particles on the face (fixed walls), gathered on every rank: s, p (NaN if dry), p(0), n
      m_face_local.clear();
      const auto &pts = p.points;
      Real xlo = 1e300, xhi = -1e300, ylo = 1e300, yhi = -1e300;
      for (const auto &pt : pts) xlo = std::min(xlo, pt[0]), xhi = std::max(xhi, pt[0]), ylo = std::min(ylo, pt[1]), yhi = std::max(yhi, pt[1]);
      for (std::size_t i = 0; i < ps.n_owned; ++i) {
        if ((Kind)ps.kind[i] != Kind::wall || ps.body[i] != 0) continue;
        if (ps.x[i] < xlo - l0 || ps.x[i] > xhi + l0 || ps.y[i] < ylo - l0 || ps.y[i] > yhi + l0) continue;
        Real d;
        std::size_t k;
        const Real s = project(pts, pr.face_s, ps.x[i], ps.y[i], &d, &k);
        if (d > 0.3 * l0) continue;
        const Real pw = ps.free_surface[i] ? std::numeric_limits<Real>::quiet_NaN() : ps.p[i];
        // the face's own normal, towards the water (a corner particle's normal is the bisector
        // of the two walls it closes and would tilt the force)
        const Real tx = pts[k + 1][0] - pts[k][0], ty = pts[k + 1][1] - pts[k][1], tl = std::hypot(tx, ty);
        Real nx = -ty / tl, ny = tx / tl;
        if (nx * ps.nx[i] + ny * ps.ny[i] < 0) nx = -nx, ny = -ny;
        m_face_local.push_back({s, pw, 0.0, nx, ny});
      }
      int n_local = (int)m_face_local.size() * 5, size;
      PetscCallMPI(MPI_Comm_size(comm, &size));
      std::vector<int> counts(size), displs(size, 0);
      PetscCallMPI(MPI_Allgather(&n_local, 1, MPI_INT, counts.data(), 1, MPI_INT, comm));
      for (int r = 1; r < size; ++r) displs[r] = displs[r - 1] + counts[r - 1];
      m_face_all.resize((std::size_t)(displs[size - 1] + counts[size - 1]) / 5);
      PetscCallMPI(MPI_Allgatherv(m_face_local.data(), n_local, MPIU_REAL, m_face_all.data(), counts.data(), displs.data(), MPIU_REAL, comm));
      fill_face_pressure(m_face_all);
      std::vector<std::array<Real, 4>> tot(m_face_all.size());
      for (std::size_t k = 0; k < m_face_all.size(); ++k) {
        const auto &a = m_face_all[k];
        tot[k] = {a[0], a[1], a[3], a[4]};
      }
      integrate_force(tot, &v[2], &v[3]);
      // the dynamic force integrates p - p(0): the total minus the first sample's total
      if (!m_sampled) pr.ref = v[2], pr.ref2 = v[3];
      v[0] = v[2] - pr.ref, v[1] = v[3] - pr.ref2;
      break;
    }
    case Type::overtopping: {
      v[0] = sm[0] * vol;
      v[1] = (m_sampled && t > pr.last_t) ? (v[0] - pr.last_volume) / (t - pr.last_t) : 0.0;
      v[2] = sm[2] * vol, v[3] = sm[1] * vol, v[4] = sm[3];
      v[5] = sm[2] > 0 ? sm[3] / (sm[2] * vol) : 0.0;
      pr.last_volume = v[0], pr.last_t = t;
      if (v[4] > pr.ke_peak) pr.ke_peak = v[4], pr.ke_density_at_peak = v[5];
      break;
    }
    case Type::runup:
      v[0] = mx[0] == kLowest ? 0.0 : mx[0] - (p.has_level ? p.level : 0.0);
      v[1] = mx[0] == kLowest ? 0.0 : mx[1];
      break;
    case Type::surface_mode: solve_mode_fit(&m_fit[pr.fit], pr.modes, p.mode, &v[0], &v[1]); break;
    }
  }
  if (!m_sampled) m_max = m_min = m_first = m_values, m_t_max.assign(m_values.size(), t), m_sampled = true;
  for (std::size_t c = 0; c < m_values.size(); ++c) {
    if (m_values[c] > m_max[c]) m_max[c] = m_values[c], m_t_max[c] = t;
    m_min[c] = std::min(m_min[c], m_values[c]);
  }
  PetscCall(PetscLogEventEnd(events::probes, 0, 0, 0, 0));
  PetscFunctionReturn(PETSC_SUCCESS);
}

std::vector<std::pair<std::string, Real>> ProbeSet::outcomes(Real bulge_volume, Real bulge_ke) const
{
  std::vector<std::pair<std::string, Real>> out;
  if (!m_sampled) return out;
  for (const auto &pr : m_probes) {
    const std::string &n = pr.spec.name;
    const std::size_t c = pr.column;
    if (pr.spec.type == Type::overtopping) {
      const Real V = m_values[c], ke = m_max[c + 4];
      // the KE density at the instant of the KE peak (the overtopped water's mean 0.5 rho v^2 then)
      out.emplace_back(n + ".volume", V);
      out.emplace_back(n + ".ke", ke);
      out.emplace_back(n + ".ke_density", pr.ke_density_at_peak);
      out.emplace_back(n + ".t_ke_max", m_t_max[c + 4]);
      if (bulge_volume > 0) out.emplace_back(n + ".volume_ratio", V / bulge_volume);
      if (bulge_ke > 0) out.emplace_back(n + ".ke_ratio", ke / bulge_ke);
    } else if (pr.spec.type == Type::runup) {
      out.emplace_back(n + ".max", m_max[c]);
    }
  }
  return out;
}

std::vector<Real> ProbeSet::memory() const
{
  std::vector<Real> m{m_sampled ? 1.0 : 0.0, (Real)m_values.size(), (Real)m_probes.size()};
  const std::size_t nv = m_values.size();
  for (const auto *v : {&m_values, &m_max, &m_min, &m_first, &m_t_max})
    for (std::size_t c = 0; c < nv; ++c) m.push_back(c < v->size() ? (*v)[c] : 0.0); // before the first sample they are empty
  for (const auto &pr : m_probes) m.insert(m.end(), {pr.ref, pr.ref2, pr.last_volume, pr.last_t, pr.ke_peak, pr.ke_density_at_peak});
  return m;
}

bool ProbeSet::set_memory(const std::vector<Real> &m)
{
  const std::size_t nv = m_values.size(), np = m_probes.size();
  if (m.size() != 3 + 5 * nv + 6 * np || m[1] != (Real)nv || m[2] != (Real)np) return false;
  m_sampled = m[0] != 0;
  std::size_t k = 3;
  for (auto *v : {&m_values, &m_max, &m_min, &m_first, &m_t_max}) v->assign(m.begin() + k, m.begin() + k + nv), k += nv;
  for (auto &pr : m_probes) {
    pr.ref = m[k], pr.ref2 = m[k + 1], pr.last_volume = m[k + 2], pr.last_t = m[k + 3], pr.ke_peak = m[k + 4], pr.ke_density_at_peak = m[k + 5];
    k += 6;
  }
  return true;
}

} // namespace cpm::probes

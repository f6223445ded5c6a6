/// \file integrator.cpp
/// \brief The CPM projection step, its regularisation (collision, shifting) and its safety checks.
#include <cpm/core/buffers.hpp>
#include <cpm/core/error.hpp>
#include <cpm/core/events.hpp>
#include <cpm/surface/free_surface.hpp>
#include <cpm/time/integrator.hpp>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>

namespace cpm::time {

using particles::ParticleStore;

namespace {
inline bool is_fluid(const ParticleStore &ps, std::size_t i) { return (Kind)ps.kind[i] == Kind::fluid; }

/// Signed distance of (x, y) from the wall line s0 (its moving body offset by xe along x), towards
/// the fluid; false where the foot of the perpendicular is off the segment (the ends belong to
/// the neighbouring segments).
inline bool wall_line_distance(const geometry::Segment &s0, Real xe, Real x, Real y, Real *d)
{
  const Real shift = s0.body == 1 ? xe : 0.0;
  const Real ax = s0.ax + shift, bx = s0.bx + shift, dx = bx - ax, dy = s0.by - s0.ay, L2 = dx * dx + dy * dy;
  const Real t = ((x - ax) * dx + (y - s0.ay) * dy) / L2;
  if (t <= 0 || t >= 1) return false;
  *d = (x - ax) * s0.nx + (y - s0.ay) * s0.ny;
  return true;
}

inline bool has_solid_neighbour(const ParticleStore &ps, const neighbors::NeighborList &nl, std::size_t i)
{
  for (std::size_t k = nl.begin(i); k < nl.end(i); ++k)
    if (!is_fluid(ps, nl[k])) return true;
  return false;
}
} // namespace

PetscErrorCode Integrator::setup(MPI_Comm comm, const casefile::CaseSpec &spec, decomp::SlabPartition slabs)
{
  PetscFunctionBeginUser;
  m_comm = comm;
  m_spec = spec;
  m_slabs = std::move(slabs);
  const Real l0 = spec.resolution.l0;
  m_prm.spec = spec.numerics;
  m_prm.l0 = l0;
  m_prm.rho = spec.fluid.density;
  m_prm.nu = spec.fluid.viscosity + spec.numerics.artificial_viscosity;
  m_prm.gx = spec.fluid.gravity[0], m_prm.gy = spec.fluid.gravity[1];
  m_prm.r_d = spec.numerics.support_ratio * l0;
  m_prm.r_e = spec.numerics.density_ratio * l0;
  // a dummy inside a stencil must find its wall particle (up to 2 sqrt(2) l0 away) locally, and
  // the particles move by up to v dt (< l0 unless the CFL bound is breached) to r* afterwards
  m_prm.halo_width = m_prm.r_d + 3.0 * l0 + l0; // + l0: the move to r* happens after the halo is chosen
  m_wendland = spec.numerics.density_kernel == casefile::NumericsSpec::DensityKernel::wendland;
  m_kernel = geometry::Wendland(0.5 * m_prm.r_d);
  m_prm.n0 = m_wendland ? geometry::lattice_wendland_density(l0, 0.5 * m_prm.r_d) : geometry::lattice_number_density(l0, m_prm.r_e);
  m_segments = geometry::wall_segments(spec.geometry);
  if (spec.geometry.domain_given) {
    m_dom_lo[0] = spec.geometry.domain_lo[0], m_dom_lo[1] = spec.geometry.domain_lo[1];
    m_dom_hi[0] = spec.geometry.domain_hi[0], m_dom_hi[1] = spec.geometry.domain_hi[1];
  } else {
    m_dom_lo[0] = m_dom_lo[1] = 1e300, m_dom_hi[0] = m_dom_hi[1] = -1e300;
    for (const auto &w : spec.geometry.walls)
      for (const auto &p : w.points)
        m_dom_lo[0] = std::min(m_dom_lo[0], p[0]), m_dom_lo[1] = std::min(m_dom_lo[1], p[1]), m_dom_hi[0] = std::max(m_dom_hi[0], p[0]),
        m_dom_hi[1] = std::max(m_dom_hi[1], p[1]);
    for (int d = 0; d < 2; ++d) m_dom_lo[d] -= 4 * l0, m_dom_hi[d] += 4 * l0;
  }
  PetscCall(m_slabs.check_width(comm, m_prm.halo_width, m_dom_lo[0], m_dom_hi[0]));
  m_surface_ratio = spec.numerics.surface_distance_ratio;
  m_walls.set_first_order_surface(spec.numerics.surface_gradient == casefile::NumericsSpec::SurfaceGradient::first);
  PetscCall(m_ppe.setup(comm));
  if (spec.wave.type == casefile::WaveSpec::Type::paddle) {
    const Real z0 = spec.flume.profile.front()[1];
    m_paddle_rest = spec.flume.profile.front()[0];
    m_paddle.emplace(wave::SolitaryWave(spec.wave.input_height, spec.flume.depth - z0, std::fabs(spec.fluid.gravity[1])), m_paddle_rest);
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

std::size_t Integrator::add_line_counter(Real x_line)
{
  m_lines.push_back({x_line, 0, 0});
  return m_lines.size() - 1;
}

std::vector<long long> Integrator::line_counters() const
{
  std::vector<long long> v;
  for (const auto &L : m_lines) v.push_back(L.net), v.push_back(L.removed);
  return v;
}

void Integrator::set_line_counters(const std::vector<long long> &v)
{
  for (std::size_t q = 0; q < m_lines.size() && 2 * q + 1 < v.size(); ++q) m_lines[q].net = (PetscInt)v[2 * q], m_lines[q].removed = (PetscInt)v[2 * q + 1];
}

void Integrator::set_body_time(Real t)
{
  if (m_paddle) m_walls.set_body_acceleration(1, m_paddle->acceleration(t), 0), m_paddle_offset = m_paddle->position(t) - m_paddle_rest;
}

void Integrator::count_crossings()
{
  ParticleStore &ps = particles;
  for (auto &L : m_lines)
    for (std::size_t i = 0; i < ps.n_owned; ++i) {
      if (!is_fluid(ps, i)) continue;
      const bool before = m_x0[i] > L.x, after = ps.x[i] > L.x;
      L.net += (PetscInt)after - (PetscInt)before;
    }
}

PetscErrorCode Integrator::keep_off_walls(StepContext &ctx)
{
  // A fluid particle closer than half a spacing to a wall line is put back to that distance and
  // loses its velocity into the wall. Collisions only remove approach speed, so in a thin film on
  // a slope a particle could otherwise creep through the wall line at a few um per step
  // (T2 at l0 = 0.02 did, on the lee face). Every push is counted.
  ParticleStore &ps = particles;
  const Real dmin = 0.5 * m_prm.l0, t_end = ctx.t + ctx.dt;
  const Real xe = m_paddle ? m_paddle->position(t_end) - m_paddle_rest : 0.0, u_paddle = m_paddle ? m_paddle->velocity(t_end) : 0.0;
  PetscInt pushes = 0;
  PetscFunctionBeginUser;
  for (std::size_t i = 0; i < ps.n_owned; ++i) {
    if (!is_fluid(ps, i) || !has_solid_neighbour(ps, m_nl, i)) continue;
    for (const auto &s0 : m_segments) {
      Real d;
      if (!wall_line_distance(s0, xe, ps.x[i], ps.y[i], &d)) continue;
      if (d < 0 || d >= dmin) continue; // behind the line: check_motion's business
      if (m_push_log) PetscCall(log_push(ctx, i, s0, d));
      ps.x[i] += (dmin - d) * s0.nx, ps.y[i] += (dmin - d) * s0.ny;
      const Real uw = s0.body == 1 ? u_paddle : 0.0;
      const Real vn = (ps.u[i] - uw) * s0.nx + ps.v[i] * s0.ny;
      if (vn < 0) ps.u[i] -= vn * s0.nx, ps.v[i] -= vn * s0.ny;
      ++pushes;
    }
  }
  ctx.wall_pushes += pushes; // local; summed over ranks when reported
  if (m_push_log) PetscCall(PetscSynchronizedFlush(m_comm, PETSC_STDOUT));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Integrator::log_push(const StepContext &ctx, std::size_t i, const geometry::Segment &s, Real d) const
{
  const ParticleStore &ps = particles;
  int n_fluid = 0;
  for (std::size_t k = m_nl.begin(i); k < m_nl.end(i); ++k) n_fluid += is_fluid(ps, m_nl[k]);
  PetscFunctionBeginUser;
  // the velocity before the push, relative to the wall, split along the line's normal (into the
  // fluid) and its tangent
  const Real uw = s.body == 1 && m_paddle ? m_paddle->velocity(ctx.t + ctx.dt) : 0.0;
  const Real vn = (ps.u[i] - uw) * s.nx + ps.v[i] * s.ny, vt = -(ps.u[i] - uw) * s.ny + ps.v[i] * s.nx;
  PetscCall(PetscSynchronizedPrintf(m_comm, "PUSH step %lld t %.6f gid %lld x %.5f y %.5f depth_l0 %.4f vn %.5f vt %.5f surface %d fluid_neighbours %d segment %.4f,%.4f-%.4f,%.4f\n",
                                    (long long)ctx.step, (double)(ctx.t + ctx.dt), (long long)ps.gid[i], (double)ps.x[i], (double)ps.y[i],
                                    (double)((0.5 * m_prm.l0 - d) / m_prm.l0), (double)vn, (double)vt, (int)ps.free_surface[i], n_fluid, (double)s.ax,
                                    (double)s.ay, (double)s.bx, (double)s.by));
  PetscFunctionReturn(PETSC_SUCCESS);
}

void Integrator::move_bodies(Real t_new, Real dt)
{
  // the paddle moves rigidly along x with Goring's trajectory; its acceleration enters the
  // Neumann condition of its walls and dummies in the next solve
  if (!m_paddle) return;
  ParticleStore &ps = particles;
  const Real shift = m_paddle->position(t_new) - m_paddle->position(t_new - dt), U = m_paddle->velocity(t_new);
  m_paddle_offset = m_paddle->position(t_new) - m_paddle_rest;
  for (std::size_t i = 0; i < ps.n_owned; ++i)
    if (ps.body[i] == 1) ps.x[i] += shift, ps.u[i] = U, ps.v[i] = 0;
  m_walls.set_body_acceleration(1, m_paddle->acceleration(t_new), 0);
}

PetscErrorCode Integrator::remove_escaped(StepContext &ctx)
{
  PetscFunctionBeginUser;
  ParticleStore &ps = particles;
  m_keep.assign(ps.n_owned, 1);
  PetscInt removed = 0;
  std::ostringstream msg;
  bool stop = false;
  for (std::size_t i = 0; i < ps.n_owned; ++i)
    if (is_fluid(ps, i) && (ps.x[i] < m_dom_lo[0] || ps.x[i] > m_dom_hi[0] || ps.y[i] < m_dom_lo[1] || ps.y[i] > m_dom_hi[1])) {
      if (m_prm.spec.on_escape == casefile::NumericsSpec::Escape::stop && !stop) {
        stop = true;
        msg << "particle " << ps.gid[i] << " left the domain at step " << ctx.step << ", t = " << ctx.t << ": at (" << ps.x[i] << ", " << ps.y[i]
            << "), outside [[" << m_dom_lo[0] << ", " << m_dom_lo[1] << "], [" << m_dom_hi[0] << ", " << m_dom_hi[1]
            << "]]; a leak in the walls? (numerics.on_escape: remove counts and removes such particles instead)";
      }
      m_keep[i] = 0, ++removed;
      for (auto &L : m_lines) L.removed += ps.x[i] > L.x;
      PetscCall(PetscInfo(nullptr, "step %" PetscInt_FMT ": particle %lld left the domain at (%g, %g) and is removed\n", ctx.step, (long long)ps.gid[i],
                          (double)ps.x[i], (double)ps.y[i]));
    }
  PetscCall(collective_check(m_comm, stop, msg.str(), PETSC_ERR_CONV_FAILED));
  PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, &removed, 1, MPIU_INT, MPI_SUM, m_comm));
  if (removed) {
    ps.compact_owned(m_keep);
    ctx.removed_total += removed;
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Integrator::balance(StepContext &ctx)
{
  const ParticleStore &ps = particles;
  const auto &b = m_spec.balance;
  PetscFunctionBeginUser;
  if (m_slabs.n_ranks() == 1 || b.interval <= 0 || ctx.step % b.interval != 0) PetscFunctionReturn(PETSC_SUCCESS);
  m_weight.resize(ps.n_owned);
  Real w[2] = {0, m_work_time}, wmax[2], wsum[2];
  for (std::size_t i = 0; i < ps.n_owned; ++i) w[0] += m_weight[i] = decomp::cost_weight((Kind)ps.kind[i]);
  PetscCallMPI(MPI_Allreduce(w, wmax, 2, MPIU_REAL, MPI_MAX, m_comm));
  PetscCallMPI(MPI_Allreduce(w, wsum, 2, MPIU_REAL, MPI_SUM, m_comm));
  const Real n = m_slabs.n_ranks();
  ctx.imbalance = wsum[0] > 0 ? wmax[0] * n / wsum[0] : 1;
  ctx.work_imbalance = wsum[1] > 0 ? wmax[1] * n / wsum[1] : 1;
  if (ctx.imbalance <= b.threshold) PetscFunctionReturn(PETSC_SUCCESS);
  decomp::SlabPartition cut;
  PetscCall(cut.rebalance(m_comm, std::vector<Real>(ps.x.begin(), ps.x.begin() + ps.n_owned), m_weight, 0.25 * m_prm.l0));
  // a flume too short for balanced slabs of halo width keeps its cut (the setup check passed on it)
  if (!cut.fits(m_prm.halo_width, m_dom_lo[0], m_dom_hi[0])) PetscFunctionReturn(PETSC_SUCCESS);
  if (cut.cuts() == m_slabs.cuts()) PetscFunctionReturn(PETSC_SUCCESS);
  m_slabs = cut;
  ++ctx.rebalances;
  PetscCall(PetscInfo(nullptr, "step %" PetscInt_FMT ": slab weights max/mean %.3f > %.3f, slabs re-cut\n", ctx.step, (double)ctx.imbalance, (double)b.threshold));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Integrator::decompose(StepContext *ctx)
{
  ParticleStore &ps = particles;
  PetscInt moved = 0;
  PetscFunctionBeginUser;
  if (ctx) PetscCall(balance(*ctx));
  PetscCall(decomp::migrate(m_comm, m_slabs, ps, &moved));
  if (ctx) ctx->n_moved = moved;
  m_nl.cell_order(ps.x, ps.y, ps.n_owned, m_prm.r_d, m_perm);
  ps.permute_owned(m_perm);
  release(m_perm);
  PetscCall(m_halo.build(m_comm, m_slabs, m_prm.halo_width, ps));
  PetscFunctionReturn(PETSC_SUCCESS);
}

std::size_t Integrator::sparse_to_surface()
{
  // The arcs see only neighbours within 2R: a cloud of particles 0.8 l0 apart with gaps between
  // can close every arc of one of them, which then gets a PPE row among too few neighbours to
  // hold water incompressible (T3 at l0 = 0.005: 106 kPa and 15.8 m/s in the lee film).
  ParticleStore &ps = particles;
  // The sums are kept for the PPE source, at the same positions r* (pressure_source).
  const Real beta = m_prm.spec.sparse_surface_density;
  std::size_t n = 0;
  m_sum_at_rows.clear();
  if (beta <= 0) return 0;
  m_sum_at_rows.assign(ps.n_owned, -1.0);
  for (std::size_t i = 0; i < ps.n_owned; ++i) {
    if (!is_fluid(ps, i) || ps.free_surface[i]) continue;
    bool truncated;
    m_sum_at_rows[i] = number_density(i, &truncated);
    if (m_sum_at_rows[i] < beta * m_prm.n0) ps.free_surface[i] = 1, ++n;
  }
  return n;
}

PetscErrorCode Integrator::detect_surface(PetscInt *dry_contacts, PetscInt *sparse)
{
  ParticleStore &ps = particles;
  PetscFunctionBeginUser;
  PetscCall(PetscLogEventBegin(events::free_surface, 0, 0, 0, 0));
  surface::ArcParams arc{m_prm.spec.arc_radius_ratio * m_prm.l0, m_prm.spec.wet_sector_shrink_deg * M_PI / 180.0, 1.2 * m_prm.l0};
  arc.wall_min_fluid = m_prm.spec.wall_min_fluid;
  arc.wall_arc_test = m_prm.spec.wall_wet == casefile::NumericsSpec::WallWet::arc;
  surface::detect(ps.x, ps.y, ps.kind, ps.nx, ps.ny, m_nl, arc, ps.free_surface);
  *sparse = (PetscInt)sparse_to_surface();
  PetscCall(m_halo.update(ps.free_surface));
  m_walls.resolve_links(ps);
  m_walls.dummy_flags(ps);
  *dry_contacts = 0;
  if (m_prm.spec.dry_wall_surface) {
    *dry_contacts = (PetscInt)m_walls.dry_wall_contact(ps, m_nl, 1.1 * m_prm.l0);
    PetscCall(m_halo.update(ps.free_surface));
    m_walls.dummy_flags(ps);
  }
  PetscCall(PetscLogEventEnd(events::free_surface, 0, 0, 0, 0));
  PetscFunctionReturn(PETSC_SUCCESS);
}

const std::uint8_t *Integrator::rowless_dummies()
{
  // No operator reads a dummy's own row: its pressure comes from its wall particle, its motion
  // from its body, and its surface flag from its wall. Left out of the list, the rows cost
  // neither search nor memory (about 5% of the entries: neighbour index, three stencil
  // coefficients and the mask, 29 bytes each).
  const ParticleStore &ps = particles;
  m_rowless.resize(ps.n_owned);
  for (std::size_t i = 0; i < ps.n_owned; ++i) m_rowless[i] = (Kind)ps.kind[i] == Kind::dummy;
  return m_rowless.data();
}

PetscErrorCode Integrator::build_geometry(StepContext *ctx)
{
  ParticleStore &ps = particles;
  PetscFunctionBeginUser;
  PetscCall(PetscLogEventBegin(events::neigh_build, 0, 0, 0, 0));
  m_nl.build(ps.x, ps.y, ps.n_owned, ps.size(), m_prm.r_d, rowless_dummies());
  PetscCall(PetscLogEventEnd(events::neigh_build, 0, 0, 0, 0));

  PetscInt dry = 0, sparse = 0;
  PetscCall(detect_surface(&dry, &sparse));

  PetscCall(PetscLogEventBegin(events::wls_build, 0, 0, 0, 0));
  const double t_wls = MPI_Wtime();
  m_walls.stencil_mask(ps, m_nl, m_active, m_want);
  const wls::WlsParams wp{m_prm.spec.weight == casefile::NumericsSpec::Weight::mps ? wls::Weight::mps : wls::Weight::quartic, m_prm.r_d, m_prm.l0,
                          m_prm.spec.min_neighbors, m_prm.spec.rcond_min};
  m_st.build(ps.x, ps.y, m_nl, m_active, m_want, wp);
  m_work_time = MPI_Wtime() - t_wls;
  PetscCall(PetscLogEventEnd(events::wls_build, 0, 0, 0, 0));
  PetscInt counts[6] = {(PetscInt)m_st.n_first, (PetscInt)m_st.n_none, dry, 0, 0, sparse};
  std::size_t first_bad = ps.n_owned;
  for (std::size_t i = 0; i < ps.n_owned; ++i) {
    if (!is_fluid(ps, i)) continue;
    ++counts[4];
    if (!ps.free_surface[i] && m_st.order[i] != wls::order_second) {
      ++counts[3];
      if (first_bad == ps.n_owned) first_bad = i;
    }
  }
  PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, counts, 6, MPIU_INT, MPI_SUM, m_comm));
  if (ctx) {
    ctx->stencil_first = counts[0], ctx->stencil_none = counts[1], ctx->dry_contact = counts[2], ctx->surface_fallbacks = counts[3];
    ctx->sparse_surface = counts[5];
    PetscCall(check_fallbacks(*ctx, counts[3], counts[4], first_bad));
  }
  if (m_surface_ratio > 0) surface_normals();
  PetscCall(m_ppe.number_rows(ps, m_st, m_halo));
  PetscFunctionReturn(PETSC_SUCCESS);
}

void Integrator::surface_normals()
{
  // The outward normal is the kernel sum's gradient, reversed, over the fluid and the wet solids
  // (a dry wall and its dummies are air to the PPE; counted as matter they would tilt a corner
  // particle's normal away from the wall); unweighted by the particles' volumes, as only its
  // direction is used. The distance is the same for every surface
  // particle: one taken from the surface particles' local mean line (deeper for a particle sunk
  // below it) was measured to be unstable, as it gives the shortest surface wave the opposite
  // sign in the pressure (docs/validation.md section 2).
  ParticleStore &ps = particles;
  m_surf_nx.assign(ps.n_owned, 0.0), m_surf_ny.assign(ps.n_owned, 0.0);
  m_surface_no_normal = 0;
  for (std::size_t i = 0; i < ps.n_owned; ++i) {
    if (!is_fluid(ps, i) || !ps.free_surface[i]) continue;
    Real cx = 0, cy = 0;
    for (std::size_t k = m_nl.begin(i); k < m_nl.end(i); ++k) {
      const std::size_t j = m_nl[k];
      if (!is_fluid(ps, j) && ps.free_surface[j]) continue;
      const Real dx = ps.x[i] - ps.x[j], dy = ps.y[i] - ps.y[j];
      const Real g = m_kernel.grad_over_r(dist(dx, dy));
      cx += g * dx, cy += g * dy;
    }
    const Real c = dist(cx, cy);
    if (!(c > 0)) { // no neighbours to point away from: the paper's p = 0, counted with the rows' fall-backs
      ++m_surface_no_normal;
      continue;
    }
    m_surf_nx[i] = -cx / c, m_surf_ny[i] = -cy / c;
  }
  m_ppe.set_surface_extrapolation(m_surface_ratio * m_prm.l0, &m_surf_nx, &m_surf_ny, m_prm.l0);
}

PetscErrorCode Integrator::check_fallbacks(const StepContext &ctx, PetscInt n_bad, PetscInt n_fluid, std::size_t first_bad)
{
  // A few interior rows without a 2nd-order fit (made p = 0) are a local blemish; many mean the
  // particle distribution no longer supports the WLS operators, and the pressure field is garbage.
  const ParticleStore &ps = particles;
  const Real limit = m_prm.spec.stencil_fallback_limit;
  PetscFunctionBeginUser;
  const bool over = n_bad > 0 && (Real)n_bad > limit * (Real)n_fluid;
  std::ostringstream msg;
  if (over && first_bad < ps.n_owned) {
    const std::size_t i = first_bad;
    std::size_t active = 0;
    for (std::size_t k = m_nl.begin(i); k < m_nl.end(i); ++k) active += m_active[k] != 0;
    msg << "numerical failure at step " << ctx.step << ", t = " << ctx.t << ": " << n_bad << " of " << n_fluid
        << " fluid particles off the free surface have no usable 2nd-order stencil (more than numerics.stencil_fallback_limit = " << limit
        << " of the fluid); the first is particle " << ps.gid[i] << " at (" << ps.x[i] << ", " << ps.y[i] << ") with " << active
        << " active neighbours and " << (m_st.order[i] == wls::order_first ? "a first-order fit only" : "no fit at all")
        << " (too few neighbours, or the moment matrix below numerics.rcond_min = " << m_prm.spec.rcond_min << ")";
  }
  PetscCall(collective_check(m_comm, over && first_bad < ps.n_owned, msg.str(), PETSC_ERR_CONV_FAILED));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Integrator::refresh_geometry()
{
  PetscFunctionBeginUser;
  PetscCall(decompose(nullptr));
  PetscCall(build_geometry(nullptr));
  release(m_sum_at_rows); // no PPE source follows at these positions
  PetscCall(m_halo.update({&particles.p}));
  m_walls.dummy_pressure(particles, m_prm.rho, m_prm.gx, m_prm.gy);
  PetscFunctionReturn(PETSC_SUCCESS);
}

ppe::WallRowMode Integrator::wall_row_mode() const
{
  if (m_prm.spec.wall_row == casefile::NumericsSpec::WallRow::laplacian) return {false, 0};
  return {true, m_prm.r_d};
}

PetscErrorCode Integrator::predictor(Real dt)
{
  PetscFunctionBeginUser;
  ParticleStore &ps = particles;
  const std::size_t n = ps.size();
  const bool hyper = m_prm.spec.hyperviscosity > 0;
  m_us.resize(n), m_vs.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    // walls and dummies get the virtual predictor v* = v_w + g dt (method.md section 9, fix 1)
    m_us[i] = ps.u[i] + m_prm.gx * dt;
    m_vs[i] = ps.v[i] + m_prm.gy * dt;
  }
  if (m_prm.nu <= 0 && !hyper) PetscFunctionReturn(PETSC_SUCCESS);
  if (hyper) m_lu.assign(n, NAN), m_lv.assign(n, NAN);
  for (std::size_t i = 0; i < ps.n_owned; ++i) {
    if (!is_fluid(ps, i) || m_st.order[i] != wls::order_second) continue;
    Real lu = 0, lv = 0;
    for (std::size_t k = m_nl.begin(i); k < m_nl.end(i); ++k) {
      const std::size_t j = m_nl[k];
      lu += m_st.lap[k] * (ps.u[j] - ps.u[i]), lv += m_st.lap[k] * (ps.v[j] - ps.v[i]);
    }
    m_us[i] += m_prm.nu * lu * dt, m_vs[i] += m_prm.nu * lv * dt;
    if (hyper) m_lu[i] = lu, m_lv[i] = lv;
  }
  if (hyper) {
    PetscCall(m_halo.update({&m_lu, &m_lv}));
    hyperviscous_damping();
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

void Integrator::hyperviscous_damping()
{
  // The approximate projection (L != D G) amplifies particle-scale velocity noise per step, and
  // the density term that damps it is left out next to the free surface, so shallow water (the
  // beach in front of a seawall, 1-5 particles deep) has nothing to stop it. A per-step
  // -C l0^4 L(L u) damps a resolved wave of length lambda by C (2 pi l0 / lambda)^4 per step and
  // a mode of wavelength 2 l0 by about 4 C (the CPM Laplacian sees that mode at about a fifth of
  // the exact eigenvalue; tests/unit/wls). Particles without a Laplacian of their own (walls,
  // dummies, and the free surface with surface_gradient: first) take the centre's, so the
  // boundary layer's and the surface's real curvature is not damped through them.
  const ParticleStore &ps = particles;
  const Real c = m_prm.spec.hyperviscosity * m_reg_scale * std::pow(m_prm.l0, 4);
  for (std::size_t i = 0; i < ps.n_owned; ++i) {
    if (std::isnan(m_lu[i])) continue;
    Real llu, llv;
    m_st.laplacians_where_defined(m_nl, m_lu, m_lv, i, &llu, &llv);
    m_us[i] -= c * llu, m_vs[i] -= c * llv;
  }
}

void Integrator::clamp_negative_pressure(StepContext &ctx)
{
  // Counted with the clamp on or off: a clamped run hides how negative the solution was (the dam
  // break's surge leaves kPa of it next to the floor each step, docs/validation.md section 3),
  // an unclamped one lets it act.
  ParticleStore &ps = particles;
  const bool clamp = m_prm.spec.clamp_negative_pressure;
  for (std::size_t i = 0; i < ps.n_owned; ++i) {
    const Real p = ps.p[i];
    if (!(p < 0)) continue;
    ++(is_fluid(ps, i) ? ctx.negative_fluid : ctx.negative_wall);
    if (p < ctx.most_negative) ctx.most_negative = p, ctx.most_negative_t = ctx.t + ctx.dt;
    if (clamp) ps.p[i] = 0;
  }
}

bool Integrator::cuts_sum(std::size_t j, Real r) const
{
  // without branches: it is asked for every neighbour of every interior row, in no pattern
  return is_fluid(particles, j) & (particles.free_surface[j] != 0) & (m_wendland | (r < m_prm.r_e));
}

Real Integrator::number_density(std::size_t i, bool *truncated) const
{
  // the MPS weight within r_e, or the Wendland kernel over the stencil support r_d (the wall and
  // two dummy layers cover it for every fluid row); truncated: a free-surface fluid neighbour
  // inside the sum's reach, so the missing air shortens it
  // Each neighbour counts with its volume (1 unless the packing fitted it), and the particle's
  // own volume beyond 1 counts through W(0): the sum over the lattice, n0, leaves the particle
  // itself out, so with unit volumes this is that sum exactly.
  const ParticleStore &ps = particles;
  Real n = 0;
  bool cut = false;
  for (std::size_t k = m_nl.begin(i); k < m_nl.end(i); ++k) {
    const std::size_t j = m_nl[k];
    const Real r = dist(ps.x[j] - ps.x[i], ps.y[j] - ps.y[i]);
    if (m_wendland) n += ps.vol[j] * m_kernel(r);
    else if (r < m_prm.r_e && r > 0) n += m_prm.r_e / r - 1.0;
    cut |= cuts_sum(j, r);
  }
  if (m_wendland) n += (ps.vol[i] - 1.0) * m_kernel(0.0);
  *truncated = cut;
  return n;
}

Real Integrator::number_density_at_row(std::size_t i, bool *truncated) const
{
  // the sum from the sparse-density rule, if it made one (the same arithmetic, so the same bits);
  // only the truncation, which needs the final surface flags, is looked at again
  if (i >= m_sum_at_rows.size() || m_sum_at_rows[i] < 0) return number_density(i, truncated);
  const ParticleStore &ps = particles;
  bool cut = false;
  for (std::size_t k = m_nl.begin(i); k < m_nl.end(i) && !cut; ++k) {
    const std::size_t j = m_nl[k];
    cut = cuts_sum(j, m_wendland ? 0.0 : dist(ps.x[j] - ps.x[i], ps.y[j] - ps.y[i]));
  }
  *truncated = cut;
  return m_sum_at_rows[i];
}

Real Integrator::divergence_of(const std::vector<Real> &u, const std::vector<Real> &v, std::size_t i) const
{
  Real div = 0;
  for (std::size_t k = m_nl.begin(i); k < m_nl.end(i); ++k) {
    if (!m_active[k]) continue;
    const std::size_t j = m_nl[k];
    div += m_st.gx[k] * (u[j] - u[i]) + m_st.gy[k] * (v[j] - v[i]);
  }
  return div;
}

void Integrator::pressure_source(Real dt)
{
  ParticleStore &ps = particles;
  using Source = casefile::NumericsSpec::Source;
  const Source src = m_prm.spec.source;
  m_src.assign(ps.n_owned, 0.0);
  m_inv_rho.assign(ps.n_owned, 1.0 / m_prm.rho);
  // the density output (update_density) takes the number densities computed here (same
  // positions r*), -1 where none was
  if (m_track_density) m_density.assign(ps.n_owned, -1.0);
  const Real dt2 = dt * dt;
  // study: the divergence u^n carries in from the last step's projection is projected again at
  // the rate 1 / regularisation_dt instead of fully every step
  const Real keep_old = m_divergence_relax != DivergenceRelax::off ? 1 - std::min<Real>(1, m_reg_scale) : 0;
  for (std::size_t i = 0; i < ps.n_owned; ++i) {
    if (ps.row[i] < 0) continue;
    bool truncated = false;
    Real ratio = 1;
    if (src != Source::divergence) {
      // number density at the predicted positions (the particles are at r* during the solve)
      const Real n = number_density_at_row(i, &truncated);
      ratio = n / m_prm.n0;
      if (m_track_density && is_fluid(ps, i)) m_density[i] = m_prm.rho * n / m_prm.n0;
    }
    if (src == Source::density) {
      m_src[i] = (1.0 - ratio) / dt2;
      m_inv_rho[i] = 1.0 / (m_prm.rho * ratio);
      continue;
    }
    const Real keep = m_divergence_relax == DivergenceRelax::everywhere || (m_divergence_relax == DivergenceRelax::interior && !truncated) ? keep_old : 0;
    Real div = divergence_of(m_us, m_vs, i);
    if (keep > 0) div -= keep * divergence_of(ps.u, ps.v, i);
    Real s = div / dt;
    if (src == Source::mixed && !truncated) {
      // Next to the free surface the sum is truncated by the missing air: no density term there.
      // Per step (1/dt^2), as in the Khayyer-Gotoh family: it damps the per-step growth of
      // the approximate projection, which a relaxation over a fixed time does not (at
      // dt = 1e-3 the sloshing tank grew noisy either way; docs/validation.md).
      // (with the old divergence kept, its density share persists too: only the fraction
      // 1 - keep of the term is new this step)
      s += m_prm.spec.density_weight * m_reg_scale * (1.0 - keep) * (1.0 - ratio) / dt2;
    }
    m_src[i] = s;
  }
  release(m_sum_at_rows); // valid at these positions only
}

void Integrator::update_density()
{
  // after pressure_source: only the fluid particles without a PPE row (the free surface) and,
  // with a divergence-only source, all of them still need their sum
  const ParticleStore &ps = particles;
  if (m_density.size() != ps.n_owned) m_density.assign(ps.n_owned, -1.0);
  for (std::size_t i = 0; i < ps.n_owned; ++i) {
    if (!is_fluid(ps, i)) {
      m_density[i] = m_prm.rho;
      continue;
    }
    if (m_density[i] >= 0) continue;
    bool truncated;
    m_density[i] = m_prm.rho * number_density(i, &truncated) / m_prm.n0;
  }
  m_density_current = true;
}

const std::vector<Real> &Integrator::density()
{
  if (!m_density_current || m_density.size() != particles.n_owned) m_density.assign(particles.n_owned, m_prm.rho);
  return m_density;
}

void Integrator::corrector(Real dt)
{
  ParticleStore &ps = particles;
  for (std::size_t i = 0; i < ps.n_owned; ++i) {
    if (!is_fluid(ps, i)) continue;
    Real px = 0, py = 0;
    for (std::size_t k = m_nl.begin(i); k < m_nl.end(i); ++k) {
      const Real dp = ps.p[m_nl[k]] - ps.p[i];
      px += m_st.gx[k] * dp, py += m_st.gy[k] * dp;
    }
    ps.u[i] = m_us[i] - dt * px / m_prm.rho;
    ps.v[i] = m_vs[i] - dt * py / m_prm.rho;
  }
}

PetscErrorCode Integrator::assemble_ppe(Real gx, Real gy)
{
  PetscFunctionBeginUser;
  PetscCall(m_ppe.assemble(particles, m_nl, m_st, m_walls, m_src, m_inv_rho, m_prm.rho, gx, gy, wall_row_mode()));
  if (m_exact_projection != 0)
    PetscCall(m_ppe.blend_exact_projection(particles, m_nl, m_st, m_active, m_walls, m_src, m_prm.rho, gx, gy, m_exact_projection, m_exact_pc_operator, m_halo,
                                           m_blend_region));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Integrator::project_again(StepContext &ctx)
{
  // The CPM Laplacian is not the product of the CPM divergence and gradient, so I - G L^-1 D is
  // not a projection: the corrected velocity keeps a divergence, and applying it again changes
  // the velocity once more. If that operator grew particle-scale noise, a step repeated with it
  // would behave like a smaller step. Homogeneous boundary data (no gravity: the body force was
  // projected by the first solve; fixed walls at rest). The source aims at the divergence the
  // first solve aimed at: the density term's share of it stays, the divergence is the new one's.
  ParticleStore &ps = particles;
  const Real dt = ctx.dt;
  PetscFunctionBeginUser;
  PetscCall(m_halo.update({&ps.u, &ps.v}));
  for (std::size_t i = 0; i < ps.n_owned; ++i) {
    if (ps.row[i] < 0) continue;
    m_src[i] += (divergence_of(ps.u, ps.v, i) - divergence_of(m_us, m_vs, i)) / dt;
  }
  const std::size_t n = ps.size();
  m_us.assign(ps.u.begin(), ps.u.begin() + n), m_vs.assign(ps.v.begin(), ps.v.begin() + n);
  m_p_main.assign(ps.p.begin(), ps.p.begin() + ps.n_owned);
  std::fill(ps.p.begin(), ps.p.begin() + ps.n_owned, Real(0)); // the increment starts from 0
  PetscCall(assemble_ppe(0.0, 0.0));
  ppe::SolveStats stats;
  PetscCall(m_ppe.solve(ps, &stats));
  PetscCheck(stats.reason > 0, m_comm, PETSC_ERR_NOT_CONVERGED, "repeated projection failed at step %" PetscInt_FMT ": KSP reason %s", ctx.step,
             KSPConvergedReasons[stats.reason]);
  // the clamp acts on the pressure that moves the fluid, the sum of the two
  if (m_prm.spec.clamp_negative_pressure)
    for (std::size_t i = 0; i < ps.n_owned; ++i) ps.p[i] = std::max(ps.p[i] + m_p_main[i], Real(0)) - m_p_main[i];
  PetscCall(m_halo.update({&ps.p}));
  m_walls.dummy_pressure(ps, m_prm.rho, 0.0, 0.0);
  m_du.assign(ps.u.begin(), ps.u.begin() + ps.n_owned), m_dv.assign(ps.v.begin(), ps.v.begin() + ps.n_owned);
  corrector(dt);
  Real sums[2] = {0, 0}, global[2];
  for (std::size_t i = 0; i < ps.n_owned; ++i) {
    if (!is_fluid(ps, i)) continue;
    sums[0] += (ps.u[i] - m_du[i]) * (ps.u[i] - m_du[i]) + (ps.v[i] - m_dv[i]) * (ps.v[i] - m_dv[i]);
    sums[1] += m_du[i] * m_du[i] + m_dv[i] * m_dv[i];
  }
  PetscCallMPI(MPI_Allreduce(sums, global, 2, MPIU_REAL, MPI_SUM, m_comm));
  if (global[1] > 0) ctx.reprojection_change += std::sqrt(global[0] / global[1]);
  for (std::size_t i = 0; i < ps.n_owned; ++i) ps.p[i] += m_p_main[i];
  PetscCall(m_halo.update({&ps.p}));
  m_walls.dummy_pressure(ps, m_prm.rho, m_prm.gx, m_prm.gy);
  PetscFunctionReturn(PETSC_SUCCESS);
}

void Integrator::collide(StepContext &ctx)
{
  // Pairs closer than distance_ratio l0 that approach each other lose (1 + e) of their normal
  // approach speed (shared equally between fluid particles; all of it against a wall), or, per
  // second (regularisation_dt), that times min(1, dt / regularisation_dt). Impulses
  // are computed from the pre-collision velocities (Jacobi), so the result is independent of the
  // particle order and of the decomposition.
  ParticleStore &ps = particles;
  const casefile::CollisionSpec &cs = m_prm.spec.collision;
  const Real dc = cs.distance_ratio * m_prm.l0, dc2 = dc * dc, e = cs.restitution;
  const Real strength = (1.0 + e) * (cs.per_second ? std::min<Real>(1.0, m_reg_scale) : 1.0);
  m_du.assign(ps.n_owned, 0.0), m_dv.assign(ps.n_owned, 0.0);
  for (std::size_t i = 0; i < ps.n_owned; ++i) {
    if (!is_fluid(ps, i)) continue;
    for (std::size_t k = m_nl.begin(i); k < m_nl.end(i); ++k) {
      const std::size_t j = m_nl[k];
      const Real dx = ps.x[j] - ps.x[i], dy = ps.y[j] - ps.y[i], d2 = dx * dx + dy * dy;
      if (d2 >= dc2 || d2 <= 0) continue; // most pairs: no square root
      const Real r = std::sqrt(d2), nx = dx / r, ny = dy / r;
      const Real vn = (ps.u[i] - ps.u[j]) * nx + (ps.v[i] - ps.v[j]) * ny;
      if (vn <= 0) continue;
      const bool fluid_pair = is_fluid(ps, j);
      const Real share = fluid_pair ? 0.5 : 1.0;
      m_du[i] -= share * strength * vn * nx, m_dv[i] -= share * strength * vn * ny;
      // each fluid pair is seen from both sides (on their owners' ranks): count it from one
      if (!fluid_pair) ++ctx.collisions_solid;
      else if (ps.gid[i] < ps.gid[j]) ++ctx.collisions_fluid;
    }
  }
  for (std::size_t i = 0; i < ps.n_owned; ++i) ps.u[i] += m_du[i], ps.v[i] += m_dv[i];
}

PetscErrorCode Integrator::shift_displacements(Real dt)
{
  // Fickian shifting (Lind et al. 2012): dr = -A h^2 grad C, grad C from the Wendland kernel with
  // support r_d over every neighbour (solids included, so walls push). In the surface region
  // (surface particles and particles with a surface neighbour) only the part tangential to the
  // surface is kept, with the normal of the nearest surface particle: there the kernel sum is
  // truncated, and the normal part would pull the sub-surface rows up without any velocity (a
  // still tank measured this: a second-row particle crept to the surface in 4 s and broke it).
  // The velocity is carried to the new position by a first-order Taylor term.
  ParticleStore &ps = particles;
  const bool by_speed = m_prm.spec.shifting.scaling == casefile::ShiftingSpec::Scaling::velocity;
  // velocity scaling has its dt already; the cap is per step in either
  const Real h = 0.5 * m_prm.r_d, A = m_prm.spec.shifting.coefficient * (by_speed ? 1 : m_reg_scale), vol = m_prm.l0 * m_prm.l0;
  const Real cap = m_prm.spec.shifting.max_fraction * m_reg_scale * m_prm.l0;
  const std::size_t n = ps.size();
  PetscFunctionBeginUser;
  m_dx.assign(n, 0.0), m_dy.assign(n, 0.0);
  m_sn_x.assign(n, 0.0), m_sn_y.assign(n, 0.0);
  m_shift_region.assign(ps.n_owned, 0);
  for (std::size_t i = 0; i < ps.n_owned; ++i) {
    if (!is_fluid(ps, i)) continue;
    Real cx = 0, cy = 0;
    for (std::size_t k = m_nl.begin(i); k < m_nl.end(i); ++k) {
      const std::size_t j = m_nl[k];
      const Real dx = ps.x[i] - ps.x[j], dy = ps.y[i] - ps.y[j];
      const Real g = m_kernel.grad_over_r(dist(dx, dy)) * vol; // the number density's kernel, h = r_d / 2
      cx += g * dx, cy += g * dy;
    }
    // D = A h^2 per step, or A h |v| dt: the same displacement per distance travelled at any dt
    const Real D = by_speed ? A * h * dist(ps.u[i], ps.v[i]) * dt : A * h * h;
    m_dx[i] = -D * cx, m_dy[i] = -D * cy;
    const Real c = dist(cx, cy);
    if (ps.free_surface[i] && c > 0) m_sn_x[i] = -cx / c, m_sn_y[i] = -cy / c;
  }
  if (m_prm.spec.shifting.surface_tangential) PetscCall(m_halo.update({&m_sn_x, &m_sn_y}));
  for (std::size_t i = 0; i < ps.n_owned; ++i) {
    if (!is_fluid(ps, i)) continue;
    Real sx = m_dx[i], sy = m_dy[i];
    m_shift_region[i] = ps.free_surface[i];
    if (m_prm.spec.shifting.surface_tangential) {
      // the normal of this particle if on the surface, else of the nearest surface neighbour
      Real nx = m_sn_x[i], ny = m_sn_y[i], best = ps.free_surface[i] ? 0 : 1e300;
      bool region = ps.free_surface[i] != 0;
      for (std::size_t k = m_nl.begin(i); k < m_nl.end(i) && !ps.free_surface[i]; ++k) {
        const std::size_t j = m_nl[k];
        if (!is_fluid(ps, j) || !ps.free_surface[j]) continue;
        const Real r = dist(ps.x[j] - ps.x[i], ps.y[j] - ps.y[i]);
        region = true;
        if (r < best) best = r, nx = m_sn_x[j], ny = m_sn_y[j];
      }
      m_shift_region[i] = region;
      if (region) {
        const Real sn = sx * nx + sy * ny;
        sx -= sn * nx, sy -= sn * ny;
      }
    }
    const Real s = dist(sx, sy);
    if (s > cap) sx *= cap / s, sy *= cap / s;
    respect_wall_cells(i, &sx, &sy);
    m_dx[i] = sx, m_dy[i] = sy;
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

void Integrator::respect_wall_cells(std::size_t i, Real *sx, Real *sy) const
{
  // Shifting must not carry fluid into a wall particle's half cell (closer than l0/2 to the wall
  // line): next to a slope the kernel sum has hollows between the wall particles at about l0/2,
  // so shifting drew particles there and keep_off_walls put them back, step after step (a
  // packed fill next to T2's beach: two particles pushed at every iteration, sliding along the
  // slope as they went). The part of the shift towards the wall is cut to what keeps 0.55 l0:
  // stopping at l0/2 itself left packed particles where the least motion towards the wall (still
  // water's round-off) made a push at every step.
  const ParticleStore &ps = particles;
  if (!has_solid_neighbour(ps, m_nl, i)) return;
  const Real dmin = 0.55 * m_prm.l0;
  for (const auto &s0 : m_segments) {
    Real d;
    if (!wall_line_distance(s0, m_paddle_offset, ps.x[i], ps.y[i], &d)) continue;
    const Real sn = *sx * s0.nx + *sy * s0.ny;
    if (d < 0 || sn >= 0 || d + sn >= dmin) continue;
    const Real keep = std::min(Real(0), dmin - d);
    *sx += (keep - sn) * s0.nx, *sy += (keep - sn) * s0.ny;
  }
}

PetscErrorCode Integrator::shift(Real dt)
{
  ParticleStore &ps = particles;
  PetscFunctionBeginUser;
  PetscCall(shift_displacements(dt));
  // all the velocity corrections from the unshifted field first: updating in place let a
  // particle's gradient see the neighbours already corrected before it, so the result depended
  // on the particle order (and with it on the rank count and the slab cuts)
  m_du.assign(ps.n_owned, 0.0), m_dv.assign(ps.n_owned, 0.0);
  for (std::size_t i = 0; i < ps.n_owned; ++i) {
    if (!is_fluid(ps, i) || (m_dx[i] == 0 && m_dy[i] == 0)) continue;
    Real ux, uy, vx, vy;
    m_st.gradients(m_nl, ps.u, ps.v, i, &ux, &uy, &vx, &vy);
    m_du[i] = ux * m_dx[i] + uy * m_dy[i], m_dv[i] = vx * m_dx[i] + vy * m_dy[i];
  }
  for (std::size_t i = 0; i < ps.n_owned; ++i)
    ps.x[i] += m_dx[i], ps.y[i] += m_dy[i], ps.u[i] += m_du[i], ps.v[i] += m_dv[i];
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Integrator::check_finite(const StepContext &ctx, const char *what)
{
  const ParticleStore &ps = particles;
  std::ostringstream msg;
  bool bad = false;
  PetscFunctionBeginUser;
  for (std::size_t i = 0; i < ps.n_owned && !bad; ++i)
    if (!std::isfinite(ps.p[i]) || !std::isfinite(ps.u[i]) || !std::isfinite(ps.v[i]) || !std::isfinite(ps.x[i]) || !std::isfinite(ps.y[i])) {
      bad = true;
      msg << "numerical failure at step " << ctx.step << ", t = " << ctx.t << ": non-finite " << what << " at particle " << ps.gid[i] << " ("
          << kind_names[(int)ps.kind[i]] << ", x = " << ps.x[i] << ", y = " << ps.y[i] << ", p = " << ps.p[i] << ")";
    }
  PetscCall(collective_check(m_comm, bad, msg.str(), PETSC_ERR_FP));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Integrator::check_motion(StepContext &ctx)
{
  ParticleStore &ps = particles;
  std::ostringstream msg;
  bool stop = false;
  PetscInt count = 0;
  PetscFunctionBeginUser;
  // the paddle's trajectory is a Newton solve: once per step, not per particle (it was 17% of a
  // T2 step when it sat in the loop below)
  const Real x_end = m_paddle ? m_paddle->position(ctx.t + ctx.dt) : 0.0;
  const Real xe_paddle = m_paddle ? x_end - m_paddle_rest : 0.0, rel_paddle = m_paddle ? x_end - m_paddle->position(ctx.t) : 0.0;
  for (std::size_t i = 0; i < ps.n_owned; ++i) {
    if (!is_fluid(ps, i)) continue;
    for (const auto &s0 : m_segments) {
      // a paddle segment is tested at its position at the end of the step, against the fluid's
      // path relative to it (both ends shifted by the paddle's displacement over the step)
      geometry::Segment s = s0;
      Real rel = 0;
      if (s0.body == 1 && m_paddle) {
        rel = rel_paddle;
        s.ax += xe_paddle, s.bx += xe_paddle;
      }
      if (!geometry::crosses(s, m_x0[i] + rel, m_y0[i], ps.x[i], ps.y[i])) continue;
      ++count;
      if (m_prm.spec.on_penetration == casefile::NumericsSpec::Penetration::stop) {
        if (!stop)
          msg << "particle " << ps.gid[i] << " went through a wall at step " << ctx.step << ", t = " << ctx.t << ": from (" << m_x0[i] << ", " << m_y0[i]
              << ") to (" << ps.x[i] << ", " << ps.y[i] << "); set numerics.on_penetration: reflect to push such particles back instead";
        stop = true;
      } else {
        // put it back where it was and remove the velocity that carried it through
        const Real tx = s.bx - s.ax, ty = s.by - s.ay, L = std::hypot(tx, ty), nx = -ty / L, ny = tx / L;
        const Real vn = ps.u[i] * nx + ps.v[i] * ny;
        ps.x[i] = m_x0[i], ps.y[i] = m_y0[i], ps.u[i] -= vn * nx, ps.v[i] -= vn * ny;
      }
      break;
    }
  }
  PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, &count, 1, MPIU_INT, MPI_SUM, m_comm));
  ctx.penetrations_total += count;
  PetscCall(collective_check(m_comm, stop, msg.str(), PETSC_ERR_CONV_FAILED));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Integrator::step(StepContext &ctx)
{
  ParticleStore &ps = particles;
  const Real dt = ctx.dt;
  PetscFunctionBeginUser;
  m_density_current = false;
  m_reg_scale = m_prm.spec.regularisation_dt > 0 ? dt / m_prm.spec.regularisation_dt : 1;
  m_jumps.begin_step(ctx.v_max, 10.0 * dist(m_prm.gx, m_prm.gy) * dt);
  PetscCall(remove_escaped(ctx));
  PetscCall(decompose(&ctx));
  // The PPE and its stencils live at the predicted positions r* = r + (v + g dt) dt (method.md
  // section 2; walls get the virtual r_w + g dt^2, fix 1). Evaluating them at r^k instead, with
  // the trapezoidal position update, amplifies every free-surface oscillation by (1 + (w dt)^2/2)
  // per step: a jittered still tank gained energy four-fold per second that way.
  const std::size_t n_local = ps.size();
  m_x0.assign(ps.x.begin(), ps.x.begin() + n_local);
  m_y0.assign(ps.y.begin(), ps.y.begin() + n_local);
  for (std::size_t i = 0; i < n_local; ++i) {
    // fixed solids have zero velocity; the paddle's is its own
    ps.x[i] += (ps.u[i] + m_prm.gx * dt) * dt;
    ps.y[i] += (ps.v[i] + m_prm.gy * dt) * dt;
  }
  m_mid_step = true;
  PetscCall(m_ppe.release_system());
  PetscCall(build_geometry(&ctx));

  PetscCall(PetscLogEventBegin(events::predictor, 0, 0, 0, 0));
  PetscCall(predictor(dt));
  PetscCall(m_halo.update({&m_us, &m_vs}));
  pressure_source(dt);
  if (m_track_density) update_density();
  PetscCall(PetscLogEventEnd(events::predictor, 0, 0, 0, 0));

  PetscCall(assemble_ppe(m_prm.gx, m_prm.gy));
  if (m_surface_ratio > 0) {
    PetscInt n = m_ppe.surface_fallbacks() + m_surface_no_normal;
    PetscCallMPI(MPI_Allreduce(&n, &ctx.surface_row_fallbacks, 1, MPIU_INT, MPI_SUM, m_comm));
  }
  // the assembly was the last reader of the entries' mask, and of the Laplacian and the
  // densities' 1 / rho unless the operator is their product (a repeated projection assembles
  // again): given back before the solve, the step's peak (the study's matrix-free blend reads
  // the mask in its products: kept for it)
  const bool stencil_op = m_ppe.reads_stencils();
  if (m_projections == 1 && !stencil_op) m_st.release_laplacian(), release(m_inv_rho);
  if (m_projections == 1 && m_exact_projection == 0) release(m_active);
  PetscCall(m_ppe.solve(ps, &ctx.ppe));
  if (m_projections == 1 && stencil_op) m_st.release_laplacian(), release(m_inv_rho);
  PetscCheck(ctx.ppe.reason > 0, m_comm, PETSC_ERR_NOT_CONVERGED,
             "PPE solve failed at step %" PetscInt_FMT ", t = %g: KSP reason %s after %" PetscInt_FMT " iterations (residual %g); try other -ppe_ksp_/-ppe_pc_ options or a smaller dt",
             ctx.step, (double)ctx.t, KSPConvergedReasons[ctx.ppe.reason], ctx.ppe.iterations, (double)ctx.ppe.residual);
  if (ctx.step == m_nan_step) {
    PetscMPIInt rank;
    PetscCallMPI(MPI_Comm_rank(m_comm, &rank));
    for (std::size_t i = 0; rank == 0 && i < ps.n_owned; ++i)
      if (is_fluid(ps, i)) {
        ps.p[i] = std::numeric_limits<Real>::quiet_NaN();
        break;
      }
  }
  PetscCall(check_finite(ctx, "pressure"));
  // the system is not read after its solve (a repeated projection assembles again): its
  // matrices, the AMG hierarchy and the Krylov vectors go now, so that the regularisation and the
  // next step's neighbour list and stencils reuse their heap instead of adding to it
  if (m_projections == 1) PetscCall(m_ppe.release_solved_system());
  clamp_negative_pressure(ctx);
  PetscCall(m_halo.update({&ps.p}));
  m_walls.dummy_pressure(ps, m_prm.rho, m_prm.gx, m_prm.gy);

  PetscCall(PetscLogEventBegin(events::corrector, 0, 0, 0, 0));
  m_u0.assign(ps.u.begin(), ps.u.begin() + ps.n_owned);
  m_v0.assign(ps.v.begin(), ps.v.begin() + ps.n_owned);
  corrector(dt);
  m_jumps.check(Stage::viscous, ps, m_u0, m_v0, m_us, m_vs);
  m_jumps.check(Stage::pressure, ps, m_us, m_vs, ps.u, ps.v);
  PetscCall(PetscLogEventEnd(events::corrector, 0, 0, 0, 0));
  for (PetscInt q = 1; q < m_projections; ++q) PetscCall(project_again(ctx));

  PetscCall(PetscLogEventBegin(events::regularise, 0, 0, 0, 0));
  if (m_prm.spec.collision.enabled) {
    PetscCall(m_halo.update({&ps.u, &ps.v}));
    m_jumps.mark(ps);
    collide(ctx);
    m_jumps.check_since_mark(Stage::collision, ps);
  }
  // r^{k+1} = r^k + (v^k + v^{k+1}) dt / 2, from r^k (not r*); solids return to where they are
  std::copy(m_x0.begin(), m_x0.end(), ps.x.begin());
  std::copy(m_y0.begin(), m_y0.end(), ps.y.begin());
  m_mid_step = false;
  if (m_position_weight == 0.5) { // the method, summed as it always was (bitwise)
    for (std::size_t i = 0; i < ps.n_owned; ++i)
      if (is_fluid(ps, i)) ps.x[i] += 0.5 * (m_u0[i] + ps.u[i]) * dt, ps.y[i] += 0.5 * (m_v0[i] + ps.v[i]) * dt;
  } else {
    const Real b = m_position_weight, a = 1 - b;
    for (std::size_t i = 0; i < ps.n_owned; ++i)
      if (is_fluid(ps, i)) ps.x[i] += (a * m_u0[i] + b * ps.u[i]) * dt, ps.y[i] += (a * m_v0[i] + b * ps.v[i]) * dt;
  }
  if (m_prm.spec.shifting.enabled) {
    PetscCall(m_halo.update({&ps.x, &ps.y, &ps.u, &ps.v}));
    m_jumps.mark(ps);
    PetscCall(shift(dt));
    m_jumps.check_since_mark(Stage::shifting, ps);
  }
  PetscCall(PetscLogEventEnd(events::regularise, 0, 0, 0, 0));
  // the step's scratch from the corrector on: not read again before the next step writes it
  for (auto *v : {&m_us, &m_vs, &m_u0, &m_v0, &m_du, &m_dv, &m_dx, &m_dy, &m_sn_x, &m_sn_y, &m_lu, &m_lv}) release(*v);
  PetscCall(check_finite(ctx, "velocity or position"));
  move_bodies(ctx.t + dt, dt);
  m_jumps.mark(ps);
  PetscCall(keep_off_walls(ctx));
  m_jumps.check_since_mark(Stage::wall_push, ps);
  PetscCall(check_motion(ctx));
  count_crossings();
  PetscCall(report_jumps(ctx));
  for (auto *v : {&m_x0, &m_y0, &m_src, &m_weight}) release(*v); // the last readers are above

  Real vmax = 0;
  for (std::size_t i = 0; i < ps.n_owned; ++i)
    if (is_fluid(ps, i)) vmax = std::max(vmax, dist(ps.u[i], ps.v[i]));
  PetscCallMPI(MPI_Allreduce(&vmax, &ctx.v_max, 1, MPIU_REAL, MPI_MAX, m_comm));
  ctx.t += dt;
  ++ctx.step;
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Integrator::report_jumps(StepContext &ctx)
{
  PetscInt jumps;
  PetscFunctionBeginUser;
  PetscCall(m_jumps.report(m_comm, ctx.step, ctx.t + ctx.dt, [this](std::size_t i) { return describe_particle(i); }, &jumps));
  ctx.velocity_jumps += jumps;
  PetscFunctionReturn(PETSC_SUCCESS);
}

std::string Integrator::describe_particle(std::size_t i) const
{
  // what the stencil and the PPE saw at r*: the neighbour with the largest pressure difference
  // is the usual suspect when the pressure correction is the stage that jumped
  const ParticleStore &ps = particles;
  int n_fluid = 0, n_solid = 0;
  std::size_t far = i;
  for (std::size_t k = m_nl.begin(i); k < m_nl.end(i); ++k) {
    const std::size_t j = m_nl[k];
    (is_fluid(ps, j) ? n_fluid : n_solid) += 1;
    if (std::abs(ps.p[j] - ps.p[i]) > std::abs(ps.p[far] - ps.p[i])) far = j;
  }
  std::ostringstream o;
  o << "particle " << ps.gid[i] << " at the end of the step at (" << ps.x[i] << ", " << ps.y[i] << ") with v = (" << ps.u[i] << ", " << ps.v[i] << "); at r*: free surface " << (int)ps.free_surface[i]
    << ", stencil order " << (int)m_st.order[i] << ", PPE row " << (ps.row[i] >= 0 ? "yes" : "no") << ", " << n_fluid << " fluid + " << n_solid << " solid neighbours, p = " << ps.p[i];
  if (i < m_src.size()) o << ", PPE source " << m_src[i];
  if (far != i)
    o << "; largest |p_j - p_i| " << std::abs(ps.p[far] - ps.p[i]) << " Pa, to " << kind_names[(int)ps.kind[far]] << " " << ps.gid[far];
  return o.str();
}

void Integrator::abandon_step()
{
  // a step that failed after the move to r* leaves the particles there: put them back at r^k
  if (!m_mid_step) return;
  std::copy(m_x0.begin(), m_x0.end(), particles.x.begin());
  std::copy(m_y0.begin(), m_y0.end(), particles.y.begin());
  m_mid_step = false;
}

PetscErrorCode Integrator::choose_dt(StepContext &ctx) const
{
  const auto &ts = m_spec.time;
  PetscFunctionBeginUser;
  const Real courant = ctx.v_max * ts.dt / m_prm.l0;
  if (ts.mode == casefile::TimeSpec::Mode::adaptive) {
    ctx.dt = ctx.v_max > 0 ? std::min(ts.dt, ts.cfl * m_prm.l0 / ctx.v_max) : ts.dt;
    if (ctx.dt < 1e-3 * ts.dt) {
      // a blow-up shows as a collapsing step; name the fastest particle
      const ParticleStore &ps = particles;
      std::ostringstream msg;
      bool mine = false;
      for (std::size_t i = 0; i < ps.n_owned && !mine; ++i)
        if (is_fluid(ps, i) && dist(ps.u[i], ps.v[i]) >= ctx.v_max) {
          mine = true;
          msg << "time step collapsed at step " << ctx.step << ", t = " << ctx.t << ": dt = " << ctx.dt << " < 1e-3 time.dt, |v| = " << ctx.v_max
              << " m/s at particle " << ps.gid[i] << " (x = " << ps.x[i] << ", y = " << ps.y[i] << "): the flow has blown up";
        }
      PetscCall(collective_check(m_comm, mine, msg.str(), PETSC_ERR_CONV_FAILED));
      SETERRQ(m_comm, PETSC_ERR_CONV_FAILED, "time step collapsed at step %" PetscInt_FMT ", t = %g: dt = %g", ctx.step, (double)ctx.t, (double)ctx.dt);
    }
  } else {
    ctx.dt = ts.dt;
    if (courant > ts.cfl_max) {
      ++ctx.cfl_breaches;
      PetscCheck(ts.on_cfl_breach != casefile::TimeSpec::CflBreach::stop, m_comm, PETSC_ERR_ARG_OUTOFRANGE,
                 "CFL bound breached at step %" PetscInt_FMT ", t = %g: v_max dt / l0 = %g > time.cfl_max = %g with fixed dt = %g; use time.mode: adaptive or a smaller dt",
                 ctx.step, (double)ctx.t, (double)courant, (double)ts.cfl_max, (double)ts.dt);
      if (ctx.cfl_breaches == 1)
        PetscCall(PetscPrintf(m_comm, "WARNING: CFL bound breached at step %" PetscInt_FMT ", t = %g: v_max dt / l0 = %g > %g (fixed dt); counted in summary.json\n", ctx.step,
                              (double)ctx.t, (double)courant, (double)ts.cfl_max));
    }
  }
  // Reach the end time exactly with steps of at least half the chosen dt: a sliver of a last step
  // would scale the density term of the source by 1/dt^2 and spoil the final pressure.
  const Real remaining = ts.end - ctx.t;
  if (remaining <= 0) ctx.dt = 0;
  else if (remaining < 2 * ctx.dt) ctx.dt = remaining / std::ceil(remaining / ctx.dt - 1e-9);
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace cpm::time

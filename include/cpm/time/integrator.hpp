/// \file integrator.hpp
/// \brief One CPM time step: the only place that orders the other modules (method.md section 2).
///
/// Sequence per step: remove escaped particles, migrate -> sort owned by cell -> halo -> move to
/// the predicted positions r* -> neighbours -> free surface and wet/dry walls -> WLS stencils ->
/// predictor (with the virtual wall predictor, method.md section 9 fix 1) -> PPE source,
/// assembly, solve -> dummy pressures -> corrector -> collision -> positions from r^k ->
/// shifting -> penetration check. choose_dt() gives the next step.
/// Collective on the communicator.
#pragma once
#include <cpm/boundary/wall_state.hpp>
#include <cpm/case/case_spec.hpp>
#include <cpm/decomp/halo.hpp>
#include <cpm/geometry/particle_generation.hpp>
#include <cpm/neighbors/neighbor_list.hpp>
#include <cpm/ppe/ppe_solver.hpp>
#include <cpm/time/velocity_jumps.hpp>
#include <cpm/wls/wls_stencil.hpp>
#include <cpm/wave/solitary.hpp>
#include <optional>
#include <string>
#include <vector>

namespace cpm::time {

/// Step state and per-step diagnostics.
struct StepContext {
  PetscInt step = 0;
  Real t = 0, dt = 0;
  Real v_max = 0;               ///< global max |v| of fluid after the step
  ppe::SolveStats ppe;
  PetscInt n_moved = 0;         ///< migrated this step
  PetscInt removed_total = 0;   ///< removed (left the domain) since the start
  PetscInt penetrations_total = 0;
  PetscInt cfl_breaches = 0;
  PetscInt wall_pushes = 0;     ///< fluid put back to l0/2 from a wall line, this rank, since the start
  long long collisions_fluid = 0, collisions_solid = 0; ///< fluid-fluid pairs / fluid-solid contacts that collided, this rank, since the start
  /// Particle-steps whose main PPE solution was negative (fluid / wall rows), this rank, since the
  /// start, and the most negative value with its time: what numerics.clamp_negative_pressure
  /// removes (or, off, lets act). After a restart rank 0 also holds the carried totals, and every
  /// rank starts from the global most negative value.
  long long negative_fluid = 0, negative_wall = 0;
  Real most_negative = 0, most_negative_t = 0;
  PetscInt surface_fallbacks = 0;  ///< fluid off the surface without a 2nd-order stencil (made p = 0) this step
  PetscInt stencil_first = 0, stencil_none = 0; ///< fallback counts this step (global)
  PetscInt dry_contact = 0;     ///< fluid made free surface by the dry-wall rule this step (global)
  PetscInt sparse_surface = 0;  ///< fluid made free surface by the sparse-density rule this step (global)
  /// free-surface fluid particles that numerics.surface_distance_ratio > 0 could not give the
  /// extrapolated row (no normal, or no inward data: PpeSolver::surface_row), p = 0 this step (global)
  PetscInt surface_row_fallbacks = 0;
  Real imbalance = 1;           ///< max / mean slab weight at the last balance check (before any re-cut)
  Real work_imbalance = 1;      ///< max / mean per-rank time of the stencil build, the step before that check
  PetscInt rebalances = 0;      ///< slab re-cuts since the start
  PetscInt velocity_jumps = 0;  ///< fluid particle-stages over the velocity-jump monitor's limit since the start (global)
  /// -cpm_study_projections N > 1: the rms fluid velocity change of each repeated projection
  /// relative to the rms fluid speed, summed since the start (divide by steps); 0 otherwise
  Real reprojection_change = 0;
};

/// What the packing of the fill did (numerics.packing; src/time/packing.cpp).
struct PackingReport {
  PetscInt iterations = 0;                   ///< shifting iterations done
  bool converged = false;                    ///< the largest shift below the surface region fell below the tolerance
  Real last_shift = 0, last_shift_rms = 0;   ///< largest and rms shift of the fluid in the last iteration, in l0
  Real last_shift_interior = 0;              ///< largest shift of the fluid below the surface region, in l0
  Real error_before[2] = {0, 0};             ///< |n/n0 - 1| over fluid with a full kernel sum: rms, largest (the fill as generated)
  Real error_packed[2] = {0, 0};             ///< the same after the shifting
  Real error_final[2] = {0, 0};              ///< and after the volume fit (= packed without it)
  Real vol_min = 1, vol_max = 1;             ///< fitted volumes, in l0^2
  PetscInt fitted = 0, cg_iterations = 0;    ///< particles whose volume was fitted, CG iterations
  Real wall_time = 0;                        ///< s
};

struct NumericsParams {
  casefile::NumericsSpec spec;
  Real l0, rho, nu, gx, gy;
  Real r_d, r_e, halo_width, n0;
};

class Integrator {
public:
  /// \brief Build from the case; particles must already be distributed to their slabs. Collective.
  PetscErrorCode setup(MPI_Comm comm, const casefile::CaseSpec &spec, decomp::SlabPartition slabs);
  /// \brief Advance by ctx.dt; fills the diagnostics and the next dt. Collective.
  PetscErrorCode step(StepContext &ctx);
  /// \brief Rebuild halo, neighbours, flags and stencils at the current positions (no time
  /// advance), so probes and output see consistent pressure flags. Collective.
  PetscErrorCode refresh_geometry();
  /// \brief Pack the fill before t = 0 (numerics.packing): shifting alone, walls fixed, until the
  /// largest shift is below the tolerance; then fit the fluid volumes so that the number density
  /// is n0 at every particle whose kernel sum is not cut by the surface. Leaves the geometry
  /// refreshed. Collective. (src/time/packing.cpp)
  PetscErrorCode pack(PackingReport *report);
  /// \brief The next dt from ctx.v_max and the case's time control. Collective (same result everywhere).
  PetscErrorCode choose_dt(StepContext &ctx) const;
  /// \brief After a failed step: put the particles back at the start-of-step positions, so the
  /// crash state is a real state. Not collective.
  void abandon_step();
  /// \brief Count fluid crossing the vertical line x = x_line from now on, exactly, particle by
  /// particle at every step (net: landward +1, seaward -1). Returns the counter's index. Not collective.
  std::size_t add_line_counter(Real x_line);
  /// This rank's share of the net crossings and of the particles removed landward of the line
  /// (they had crossed); sum over ranks for the total. Not collective.
  PetscInt line_crossings(std::size_t q) const { return m_lines[q].net; }
  PetscInt line_removed(std::size_t q) const { return m_lines[q].removed; }
  /// This rank's line counters (net and removed of each, in order), to save and to put back
  /// (a restart gives the global totals to rank 0 and zeros elsewhere). Not collective.
  std::vector<long long> line_counters() const;
  void set_line_counters(const std::vector<long long> &v);
  /// After a restart at time t: the moving bodies' accelerations as the step that reached t left them.
  void set_body_time(Real t);
  /// The paddle's position, velocity and acceleration at time t (0 without a paddle).
  Real paddle_position(Real t) const { return m_paddle ? m_paddle->position(t) - m_paddle_rest : 0.0; }
  Real paddle_velocity(Real t) const { return m_paddle ? m_paddle->velocity(t) : 0.0; }
  const std::optional<wave::GoringPaddle> &paddle() const { return m_paddle; }

  /// rho n/n0 of each owned particle from the number density at the last step's predicted
  /// positions (the density kernel of the PPE source); rho for solids and before the first step.
  /// Computed in every step only after set_track_density(true) (snapshots that write density).
  const std::vector<Real> &density();
  void set_track_density(bool on) { m_track_density = on; }
  /// Testing: at this step, rank 0's first fluid particle gets a NaN pressure right after the
  /// solve, so the fault path (detection, collective stop, crash outputs) can be provoked.
  void inject_nan_at_step(PetscInt step) { m_nan_step = step; }
  /// Study instruments of the projection (docs/validation.md section 5; Simulation checks them):
  /// projections per step (1 is the method), and the divergence u^n carries in projected at the
  /// rate 1 / numerics.regularisation_dt instead of fully every step: at every PPE row, or only
  /// where the density term acts (its kernel sum whole, away from the free surface); and the
  /// fluid rows of the PPE blended towards the exact projection D G by the fraction `exact`
  /// (PpeSolver::blend_exact_projection; 0 is the method), preconditioned from the blend itself
  /// with exact_pc_operator, else from L.
  enum class DivergenceRelax { off, everywhere, interior };
  void set_study(PetscInt projections, DivergenceRelax relax, Real exact, bool exact_pc_operator)
  {
    m_projections = projections, m_divergence_relax = relax, m_exact_projection = exact, m_exact_pc_operator = exact_pc_operator;
  }
  /// Study instrument (-cpm_study_position_weight): the weight b of v^{k+1} in the position
  /// update r^{k+1} = r^k + ((1 - b) v^k + b v^{k+1}) dt; the method's trapezoid is b = 1/2.
  void set_position_weight(Real b) { m_position_weight = b; }
  /// numerics.surface_distance_ratio's d and outward normal of owned particle i at the last geometry
  /// build (all 0 off the free surface, without a normal, or with the ratio 0).
  void surface_row_geometry(std::size_t i, Real *d, Real *nx, Real *ny) const
  {
    const bool have = i < m_surf_nx.size() && (m_surf_nx[i] != 0 || m_surf_ny[i] != 0);
    *d = have ? m_surface_ratio * m_prm.l0 : 0, *nx = have ? m_surf_nx[i] : 0, *ny = have ? m_surf_ny[i] : 0;
  }
  /// Study instrument (-cpm_study_exact_projection_region): the fluid rows the blend acts on.
  void set_blend_region(ppe::PpeSolver::BlendRegion r) { m_blend_region = r; }
  /// The velocity-jump monitor's ratio (velocity_jumps.hpp; 0: off).
  void set_jump_ratio(Real ratio) { m_jumps.configure(ratio); }
  Real jump_ratio() const { return m_jumps.ratio(); }
  /// -cpm_push_log: keep_off_walls prints each push (where, how deep in the l0/2 band, the
  /// approach speed it removed), for finding where a run's wall pushes come from.
  void set_push_log(bool on) { m_push_log = on; }
  /// Print and count the jumps of the step so far (step() does at its end; after a failed step
  /// the caller does, so the failing step's jumps are seen). Collective; reports a step once.
  PetscErrorCode report_jumps(StepContext &ctx);

  particles::ParticleStore particles;
  const NumericsParams &params() const { return m_prm; }
  const decomp::SlabPartition &slabs() const { return m_slabs; }
  const neighbors::NeighborList &neighbor_list() const { return m_nl; }
  const wls::Stencils &stencils() const { return m_st; }
  /// The neighbour entries' stencil mask of the last geometry build; empty once a step's PPE is
  /// assembled (its last reader; given back before the solve, the memory peak).
  const std::vector<std::uint8_t> &active() const { return m_active; }
  const boundary::WallState &walls() const { return m_walls; }
  ppe::PpeSolver &ppe_solver() { return m_ppe; }
  decomp::Halo &halo() { return m_halo; }
  MPI_Comm comm() const { return m_comm; }

private:
  PetscErrorCode decompose(StepContext *ctx);
  PetscErrorCode build_geometry(StepContext *ctx);
  const std::uint8_t *rowless_dummies(); ///< the neighbour list's rowless mask: the owned dummies
  PetscErrorCode remove_escaped(StepContext &ctx);
  PetscErrorCode predictor(Real dt);
  void hyperviscous_damping();
  ppe::WallRowMode wall_row_mode() const;
  void pressure_source(Real dt);
  void corrector(Real dt);
  /// the CPM divergence of (u, v) at owned particle i over the active stencil entries
  Real divergence_of(const std::vector<Real> &u, const std::vector<Real> &v, std::size_t i) const;
  /// Study instrument (-cpm_study_projections): project the corrected velocity once more with
  /// the same operators, homogeneous boundary data and the first solve's divergence target.
  PetscErrorCode project_again(StepContext &ctx);
  void collide(StepContext &ctx);
  PetscErrorCode shift(Real dt);
  PetscErrorCode shift_displacements(Real dt);
  void respect_wall_cells(std::size_t i, Real *sx, Real *sy) const;
  PetscErrorCode balance(StepContext &ctx);
  PetscErrorCode check_fallbacks(const StepContext &ctx, PetscInt n_bad, PetscInt n_fluid, std::size_t first_bad);
  PetscErrorCode check_motion(StepContext &ctx);
  PetscErrorCode check_finite(const StepContext &ctx, const char *what);
  void clamp_negative_pressure(StepContext &ctx);
  void move_bodies(Real t_new, Real dt);
  PetscErrorCode keep_off_walls(StepContext &ctx);
  PetscErrorCode log_push(const StepContext &ctx, std::size_t i, const geometry::Segment &s, Real d) const;
  void count_crossings();
  void update_density();
  Real number_density(std::size_t i, bool *truncated) const;
  /// number_density for a PPE row in the step's source, from the sparse-density rule's sums
  Real number_density_at_row(std::size_t i, bool *truncated) const;
  /// a free-surface fluid neighbour j at distance r shortens the kernel sum (the missing air)
  bool cuts_sum(std::size_t j, Real r) const;
  PetscErrorCode detect_surface(PetscInt *dry_contacts, PetscInt *sparse);
  /// owned interior fluid below numerics.sparse_surface_density n0 made free surface; how many
  std::size_t sparse_to_surface();
  PetscErrorCode density_error(Real err[2]);
  PetscErrorCode fit_volumes(PackingReport *report);
  std::string describe_particle(std::size_t i) const;

  struct LineCounter {
    Real x;
    PetscInt net = 0, removed = 0;
  };
  std::vector<LineCounter> m_lines;
  std::optional<wave::GoringPaddle> m_paddle;
  Real m_paddle_rest = 0;
  Real m_paddle_offset = 0; ///< where the paddle's walls are now, from their rest position
  std::vector<std::uint8_t> m_shift_region; ///< owned: in the surface region at the last shift (surface particle or a surface neighbour)

  MPI_Comm m_comm = MPI_COMM_NULL;
  casefile::CaseSpec m_spec;
  NumericsParams m_prm{};
  decomp::SlabPartition m_slabs;
  double m_work_time = 0; ///< this rank's time in the stencil build (local work, no messages) of the last step
  decomp::Halo m_halo;
  neighbors::NeighborList m_nl;
  wls::Stencils m_st;
  boundary::WallState m_walls;
  ppe::PpeSolver m_ppe;
  std::vector<geometry::Segment> m_segments;
  Real m_dom_lo[2] = {0, 0}, m_dom_hi[2] = {0, 0};
  bool m_wendland = false;
  geometry::Wendland m_kernel; ///< the number density's and the shifting's kernel (h = r_d / 2)
  bool m_mid_step = false; ///< particles are at r*, m_x0/m_y0 hold r^k
  Real m_reg_scale = 1;    ///< this step's factor on the per-step regularisations (numerics.regularisation_dt)
  // per-step scratch, kept to avoid allocation
  std::vector<std::uint8_t> m_active, m_want, m_keep;
  std::vector<std::uint8_t> m_rowless; ///< owned: 1 for a dummy (rowless_dummies)
  std::vector<Real> m_lu, m_lv; ///< CPM Laplacian of u, v (NaN where a particle has none), for the hyperviscosity
  std::vector<Real> m_us, m_vs, m_u0, m_v0, m_x0, m_y0, m_src, m_inv_rho, m_du, m_dv, m_dx, m_dy, m_sn_x, m_sn_y;
  std::vector<std::size_t> m_perm;
  std::vector<Real> m_density;
  /// owned: the sparse-density rule's kernel sums, -1 where it made none; valid from build_geometry
  /// to the step's pressure_source (the same positions), cleared by it and by refresh_geometry
  std::vector<Real> m_sum_at_rows;
  std::vector<Real> m_weight; ///< slab cost weight per owned particle (balance checks)
  bool m_density_current = false, m_track_density = false;
  PetscInt m_nan_step = -1;
  PetscInt m_projections = 1; ///< projections per step (-cpm_study_projections; 1 is the method)
  std::vector<Real> m_p_main;
  DivergenceRelax m_divergence_relax = DivergenceRelax::off; ///< -cpm_study_divergence_per_second
  Real m_exact_projection = 0; ///< -cpm_study_exact_projection
  bool m_exact_pc_operator = false; ///< -cpm_study_exact_projection_pc_operator
  Real m_position_weight = 0.5;     ///< -cpm_study_position_weight (0.5 is the method)
  /// numerics.surface_distance_ratio, d / l0 (0 is the paper's p = 0): the free surface's fluid
  /// particles get the PPE row p + d n . grad p = 0 (PpeSolver::set_surface_extrapolation)
  Real m_surface_ratio = 0;
  std::vector<Real> m_surf_nx, m_surf_ny; ///< owned: the surface rows' outward normals, (0, 0) for none (surface_normals)
  PetscInt m_surface_no_normal = 0; ///< owned surface particles of the last surface_normals without a normal (p = 0)
  ppe::PpeSolver::BlendRegion m_blend_region = ppe::PpeSolver::BlendRegion::all; ///< -cpm_study_exact_projection_region
  /// the outward normal n of every owned free-surface fluid particle at the step's positions
  void surface_normals();
  /// assemble the PPE (and, with the study, blend it towards D G) with this boundary data
  PetscErrorCode assemble_ppe(Real gx, Real gy);
  VelocityJumps m_jumps;
  bool m_push_log = false;
};

} // namespace cpm::time

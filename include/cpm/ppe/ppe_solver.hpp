/// \file ppe_solver.hpp
/// \brief The pressure Poisson equation: row numbering, the operator (applied through the step's
/// stencils, or assembled as a distributed MatMPIAIJ), the preconditioning matrix, KSP solve.
///
/// Unknowns are owned fluid particles off the free surface and wet wall particles, both with a
/// 2nd-order stencil; free-surface fluid and dry walls are p = 0 and are eliminated; a dummy j is
/// eliminated through its wall w: p_j = p_w + rho g.(r_j - r_w) (coefficient on w's column, the
/// constant on the right-hand side). Row i reads  sum_j (L_ij / rho_i) (p_j - p_i) = s_i,  stored
/// negated so the diagonal is positive. Rows are numbered in the owned (cell) order, contiguous
/// per rank. The KSP has the prefix `ppe_` and defaults to GMRES + hypre BoomerAMG; every choice is
/// a PETSc option. Collective on the communicator.
///
/// The operator the Krylov method multiplies by is, by default, a MatShell that evaluates each
/// Laplacian row from the stencils' coefficients as sum_k L_k (p_i - p_j) / rho_i, and only the
/// few other rows (wall extrapolation, extrapolated surface) from stored entries: the whole
/// matrix's CSR (12 bytes an entry) is not held. It is assembled instead where something needs
/// its entries: a preconditioner set up on the whole matrix (-ppe_pc_drop_tol 0, the rest after a
/// failed sparsified one), -ppe_ksp_view_mat, the exact-projection study, -ppe_operator assembled.
///
/// Options Database Keys: every `-ppe_ksp_*`, `-ppe_pc_*` option; the code defaults are
/// `-ppe_ksp_type gmres -ppe_pc_type hypre -ppe_pc_hypre_type boomeramg -ppe_ksp_rtol 1e-8`;
/// `-ppe_operator stencils|assembled`.
#pragma once
#include <cpm/boundary/wall_state.hpp>
#include <cpm/decomp/halo.hpp>
#include <cpm/wls/wls_stencil.hpp>
#include <petscksp.h>
#include <vector>

namespace cpm::ppe {

struct SolveStats {
  PetscInt iterations = 0;
  PetscReal residual = 0;
  KSPConvergedReason reason = KSP_CONVERGED_ITERATING;
  PetscInt rows_global = 0;
  bool reused = false;  ///< the preconditioner of an earlier step was used
  bool reuse_fallback = false; ///< a reused preconditioner ran out of iterations and was set up anew
  bool pmat_fallback = false;  ///< the sparsified preconditioning matrix failed; solved again with the whole matrix
  bool resized = false; ///< the unknowns changed in number on some rank since the last step (the KSP made anew: no preconditioner reused)
  bool stencil_operator = false; ///< the Krylov method multiplied through the stencils (not by an assembled matrix)
};

/// How wet wall particles enter the PPE: with the CPM Laplacian row (extrapolate = false), or with
/// p_w = sum_f w_f (p_f + rho g.(r_w - r_f)) / sum_f w_f over fluid within `radius` (extrapolate = true).
struct WallRowMode {
  bool extrapolate = false;
  Real radius = 0;
};

/// One entry of a PPE row: global column and coefficient.
struct RowEntry {
  PetscInt col;
  PetscScalar val;
};

/// A matrix's rows on this rank, split as MatCreateMPIAIJWithSplitArrays takes them: the local
/// ("diagonal") block with local columns and the off-process block with global ones.
struct SplitCsr {
  std::vector<PetscInt> di, dj, oi, oj;
  std::vector<PetscScalar> da, oa;
  void clear()
  {
    di.assign(1, 0), oi.assign(1, 0);
    dj.clear(), da.clear(), oj.clear(), oa.clear();
  }
};

class PpeSolver {
public:
  PpeSolver() = default;
  PpeSolver(const PpeSolver &) = delete;
  PpeSolver &operator=(const PpeSolver &) = delete;
  ~PpeSolver();

  /// \brief Create the KSP with defaults, then apply the options database. Collective on comm.
  PetscErrorCode setup(MPI_Comm comm);
  /// \brief numerics.surface_distance_ratio (docs/validation.md sections 2 and 4): the free
  /// surface's fluid particles become unknowns with the row p_i + d_i n_i . grad p_i = 0 (grad p
  /// the particle's own CPM gradient), the pressure extrapolated to zero at distance d_i beyond
  /// the particle along its outward normal n_i, instead of p_i = 0 at its centre. Every particle
  /// the flag marks gets it: the arc test's, and those the sparse-density and dry-wall rules add.
  /// n per owned particle; one without a normal, (0, 0), keeps the method's row. Null (the
  /// default) is the method.
  void set_surface_extrapolation(Real distance, const std::vector<Real> *nx, const std::vector<Real> *ny, Real l0)
  {
    m_surf_distance = distance, m_surf_nx = nx, m_surf_ny = ny, m_l0 = l0;
  }
  /// Extrapolated surface rows of the last assembly that fell back to p = 0, on this rank.
  PetscInt surface_fallbacks() const { return m_surface_fallbacks; }
  /// \brief Number the unknowns (owned), refresh ghost row numbers through the halo. Collective.
  PetscErrorCode number_rows(particles::ParticleStore &ps, const wls::Stencils &st, decomp::Halo &halo);
  /// \brief Assemble A (or its stencil product), the preconditioning matrix and b. `source` and
  /// `inv_rho` are per owned particle. Everything given must stay as it is while the operator is
  /// used (until release_solved_system or the next assembly) if reads_stencils() is then true:
  /// the product reads the stencils' Laplacian, inv_rho, the particles and the halo of
  /// number_rows. Collective.
  PetscErrorCode assemble(const particles::ParticleStore &ps, const neighbors::NeighborList &nl, const wls::Stencils &st, const boundary::WallState &walls,
                          const std::vector<Real> &source, const std::vector<Real> &inv_rho, Real rho0, Real gx, Real gy, WallRowMode wall_mode = {});
  /// \brief Study (-cpm_study_exact_projection c, docs/validation.md section 5): after assemble, the
  /// fluid rows become (1 - c) L + c D G, D the CPM divergence over the corrected (fluid) velocities
  /// and G the corrector's gradient with the pressure's boundary rules (p = 0 off the unknowns, a
  /// dummy through its wall), so that at c = 1 the corrected velocity meets the source's divergence
  /// exactly. Wall rows stay. Applied matrix-free and preconditioned from the Laplacian, or, with
  /// pc_operator, assembled and preconditioned from itself (D G is near-singular: for a direct
  /// solve). Collective.
  /// Where the blend acts (-cpm_study_exact_projection_region): every fluid row, only the rows
  /// with a free-surface fluid neighbour (within r_d of the surface), or only the others.
  enum class BlendRegion { all, surface, interior };
  PetscErrorCode blend_exact_projection(const particles::ParticleStore &ps, const neighbors::NeighborList &nl, const wls::Stencils &st,
                                        const std::vector<std::uint8_t> &active, const boundary::WallState &walls, const std::vector<Real> &source,
                                        Real rho0, Real gx, Real gy, Real c, bool pc_operator, decomp::Halo &halo,
                                        BlendRegion region = BlendRegion::all);
  /// \brief Free the last step's system: both matrices (their arrays keep their capacity for
  /// the next assembly), the vectors, and the KSP with its preconditioner's set-up and Krylov
  /// vectors (a fresh KSP is made from the options). Called before the next step's stencils are
  /// built, so that the preconditioner and the stencils' Laplacian, freed after the assembly,
  /// are not held at once. Nothing with -ppe_pc_reuse_max, whose set-up must outlive the step.
  /// Collective.
  PetscErrorCode release_system();
  /// The same once the step's solve is done, but the KSP is only reset (its set-up, operators and
  /// Krylov vectors freed; its viewers kept open, so that a -ppe_ksp_view_mat dump is completed
  /// when it is destroyed): release_system() at the next step makes the fresh one. Nothing with
  /// -ppe_pc_reuse_max. Collective.
  PetscErrorCode release_solved_system();
  /// \brief Solve with ps.p as the initial guess; owned p updated (unknowns solved, others 0). Collective.
  PetscErrorCode solve(particles::ParticleStore &ps, SolveStats *stats);
  /// \brief y = A x for x given per owned particle by a field (non-unknowns ignored); for tests. Collective.
  PetscErrorCode apply(const particles::ParticleStore &ps, const std::vector<Real> &field, std::vector<Real> &result);
  /// The last assembly's operator is the stencil product (a MatShell): the stencils' Laplacian
  /// and inv_rho are read until its solve is done.
  bool reads_stencils() const { return m_stencil_op; }
  /// -ppe_operator's value: "stencils" (the default) or "assembled"
  const char *operator_option() const { return m_operator == Operator::stencils ? "stencils" : "assembled"; }
  /// The operator as an assembled MatMPIAIJ, built from the last assembly's inputs if it is the
  /// stencil product (bitwise the matrix -ppe_operator assembled gives). Collective.
  PetscErrorCode assemble_operator();
  KSP ksp() const { return m_ksp; }
  Mat matrix() const { return m_A; } ///< the operator: the stencil product or the assembled matrix
  Mat preconditioning_matrix() const { return m_P ? m_P : m_A; } ///< what the preconditioner is built from
  PetscInt n_local() const { return m_n_local; }
  /// Steps still to be preconditioned by the whole matrix after a failed sparsified one (the
  /// same on every rank; checkpointed, so that a continuation is bitwise the run it continues).
  PetscInt rest_left() const { return m_rest_left; }
  void set_rest_left(PetscInt n) { m_rest_left = n; }

private:
  Mat op() const { return m_op ? m_op : m_A; } ///< the operator solved with
  Mat pmat() const { return m_op && m_op_pmat ? m_op : m_P ? m_P : m_A; } ///< the one preconditioned from
  PetscErrorCode create_ksp(); ///< a KSP from the code's defaults and the options database
  PetscErrorCode renew_ksp();  ///< the KSP destroyed (its set-up and Krylov vectors) and made again
  PetscErrorCode destroy_matrices(); ///< the last assembly's operator, its study blend and its preconditioning matrix
  // the study's operators (exact_projection.cpp): assembled, the corrector's gradient at the owned
  // fluid (rows in m_fluid_col's numbering) with the dummies' hydrostatic offsets g0, the
  // divergence at the fluid PPE rows, and their blend into m_op (dg0: D g0 per row); matrix-free,
  // D G applied to a pressure field (study_apply_dg) inside a MatShell's product
  PetscErrorCode study_gradient(const particles::ParticleStore &ps, const neighbors::NeighborList &nl, const wls::Stencils &st,
                                const boundary::WallState &walls, Real rho0, Real gx, Real gy, PetscInt n_fluid, PetscInt per_row, Mat G[2], Vec g0[2]);
  PetscErrorCode study_divergence(const particles::ParticleStore &ps, const neighbors::NeighborList &nl, const wls::Stencils &st,
                                  const std::vector<std::uint8_t> &active, PetscInt n_fluid, PetscInt per_row, Mat D[2]);
  PetscErrorCode study_assembled_blend(const particles::ParticleStore &ps, const neighbors::NeighborList &nl, const wls::Stencils &st,
                                       const std::vector<std::uint8_t> &active, const boundary::WallState &walls, Real rho0, Real gx, Real gy, Real c,
                                       decomp::Halo &halo, std::vector<Real> &dg0);
  void study_virtual_share(const particles::ParticleStore &ps, const neighbors::NeighborList &nl, const wls::Stencils &st,
                           const std::vector<std::uint8_t> &active, const boundary::WallState &walls, Real gx, Real gy);
  PetscErrorCode study_apply_dg(std::vector<Real> &p, bool offsets, std::vector<Real> &out);
  /// m_blend, and m_dg_needed: the particles whose gradient a blended row reads (itself and its
  /// neighbours); the product evaluates G and D only there, so that a region costs its size
  PetscErrorCode study_blend_rows(const particles::ParticleStore &ps, const neighbors::NeighborList &nl, Real c, BlendRegion region, decomp::Halo &halo);
  static PetscErrorCode study_blend_mult(Mat shell, Vec x, Vec y);
  /// what the matrix-free product reads: the step's particles, stencils and boundary data (valid
  /// from blend_exact_projection until the next assembly)
  struct Shell {
    const particles::ParticleStore *ps = nullptr;
    const neighbors::NeighborList *nl = nullptr;
    const wls::Stencils *st = nullptr;
    const std::vector<std::uint8_t> *active = nullptr;
    const boundary::WallState *walls = nullptr;
    decomp::Halo *halo = nullptr;
    Real rho0 = 0, gx = 0, gy = 0, c = 0;
  } m_shell;
  std::vector<Real> m_sp, m_sgx, m_sgy, m_sdg; ///< the matrix-free product's pressure, gradient and D G
  std::vector<Real> m_blend; ///< the blend's fraction per local row (c in its region, else 0)
  std::vector<std::uint8_t> m_dg_needed; ///< per particle (owned and ghost): its gradient enters a blended row
  PetscErrorCode load_guess(const particles::ParticleStore &ps); ///< the current pressures as the initial guess
  /// After a failed attempt (its iterations added to wasted): solve again from the same guess
  /// with a fresh preconditioner built on pmat.
  PetscErrorCode solve_again(const particles::ParticleStore &ps, Mat pmat, PetscBool error_if_not_converged, PetscInt *wasted, KSPConvergedReason *reason);
  /// What the last assembly read, kept for the stencil product and for assembling the operator
  /// later (assemble_operator).
  struct Inputs {
    const particles::ParticleStore *ps = nullptr;
    const neighbors::NeighborList *nl = nullptr;
    const wls::Stencils *st = nullptr;
    const boundary::WallState *walls = nullptr;
    const std::vector<Real> *source = nullptr, *inv_rho = nullptr;
    Real rho0 = 0, gx = 0, gy = 0;
    WallRowMode wall_mode;
  } m_in;
  decomp::Halo *m_halo = nullptr; ///< number_rows's, for the ghosts' values in the stencil product
  /// Row i's entries into e (unsorted; a dummy's on its wall's column), with its right-hand side
  /// in *rhs; *laplacian: the row is sum_k L_k (p_i - p_j) / rho_i over the stencil.
  std::size_t row_entries(std::size_t i, RowEntry *e, Real *rhs, bool *laplacian);
  /// The operator as -ppe_operator sets it: stencils (default) or assembled.
  enum class Operator { stencils, assembled } m_operator = Operator::stencils;
  PetscBool m_view_mat = PETSC_FALSE; ///< -ppe_ksp_view_mat asks for the operator's entries
  bool m_stencil_op = false;          ///< m_A is the stencil product
  static PetscErrorCode stencil_mult(Mat shell, Vec x, Vec y);
  /// x's values by owned particle into q (sized to the owned and the ghosts; 0 off the unknowns)
  PetscErrorCode unknowns_by_particle(const particles::ParticleStore &ps, Vec x, std::vector<Real> &q) const;
  /// p (given at the owned particles) completed: the ghosts' from their owners, then every
  /// dummy's through its wall (WallState::dummy_value: with its hydrostatic offset at rho, none at 0)
  PetscErrorCode complete_by_particle(const particles::ParticleStore &ps, decomp::Halo &halo, const boundary::WallState &walls, Real rho, Real gx, Real gy,
                                      std::vector<Real> &p) const;
  // The stencil product's rows that are not Laplacian rows (wall extrapolation, extrapolated
  // surface), stored: local row, CSR offsets, and entries by the particle that supplies the value
  std::vector<PetscInt> m_xrow, m_xptr;
  std::vector<std::uint32_t> m_xpart;
  std::vector<PetscScalar> m_xval;
  std::vector<std::uint32_t> m_row_part; ///< the owned particle of each local row
  std::vector<std::pair<PetscInt, std::uint32_t>> m_ghost_rows; ///< (row, ghost particle), by row
  std::vector<Real> m_q; ///< the product's operand per particle, ghosts included (0 off the unknowns)
  void index_columns(); ///< m_row_part and m_ghost_rows for particle_of_column; the stored rows cleared
  static constexpr std::uint32_t no_particle = ~std::uint32_t(0);
  std::uint32_t particle_of_column(PetscInt col) const; ///< the owned or ghost particle of a column, or no_particle
  MPI_Comm m_comm = MPI_COMM_NULL;
  KSP m_ksp = nullptr;
  Mat m_A = nullptr;
  Mat m_op = nullptr; ///< the study's blended operator (blend_exact_projection), else none
  PetscBool m_op_pmat = PETSC_FALSE; ///< the study's preconditioner from m_op, not from the Laplacian
  std::vector<PetscInt> m_fluid_col; ///< the study's global numbering of the fluid, ghosts included
  std::vector<Real> m_virtual;       ///< the study's share of the source from the solids' virtual predictor
  Vec m_b = nullptr, m_x = nullptr;
  PetscInt m_n_local = 0, m_row_begin = 0;
  PetscInt m_last_local = -1; ///< the unknowns of the last assembly on this rank (-1: none yet)
  bool m_resized = true;
  bool m_ksp_fresh = true; ///< the KSP has not been set up since it was made
  // Preconditioner reuse across steps (-ppe_pc_reuse_max N, -ppe_pc_reuse_growth F): the AMG
  // hierarchy of an earlier step preconditions the new matrix while the unknowns keep their
  // number, at most N steps, and until the iterations exceed F times those of the set-up step.
  PetscInt m_reuse_max = 0, m_reused = 0, m_setup_its = 0;
  PetscReal m_reuse_growth = 1.5;
  // The preconditioner's own matrix (-ppe_pc_drop_tol T > 0): the PPE matrix without the
  // off-diagonal entries below T times the row's largest, their sum lumped into the diagonal so
  // that the row sums stay; the AMG set-up then works on a sparser graph. 0: the PPE matrix
  // (as during a rest, m_rest_left > 0).
  // At 0.3 an interior row keeps its 8 nearest neighbours of about 28 (the WLS weights fall
  // steeply with distance): PPE time (set-up + solve) -13..-44%, the answer the same to rtol
  // (docs/performance.md).
  PetscReal m_drop_tol = 0.3;
  // After a solve preconditioned by m_P fails (and is redone with the whole matrix), the next
  // m_drop_rest steps are preconditioned by the whole matrix (-ppe_pc_drop_rest); m_rest_left
  // counts them down. Every rank decides alike: the converged reason is global. Why a rest: a
  // failed attempt may run to -ppe_ksp_max_it before it gives up, while a step on the whole
  // matrix costs at most about 1.8x the PPE time (docs/performance.md): 20 steps of rest bound
  // what a system the sparsified matrix cannot serve costs, at about 8 steps' time a failure.
  PetscInt m_drop_rest = 20, m_rest_left = 0;
  Mat m_P = nullptr;
  SplitCsr m_pcsr; ///< m_P's storage, as m_csr is m_A's
  // The matrix's own storage, handed to PETSc without a copy, so it must outlive m_A and stay
  // untouched while it lives (PETSc compacts the off-process columns to local ones in place).
  SplitCsr m_csr;
  std::vector<PetscScalar> m_rhs;
  std::vector<RowEntry> m_rowbuf; ///< one row's entries, before they are sorted into the blocks
  // The extrapolated surface rows (set_surface_extrapolation); null: the paper's p = 0
  const std::vector<Real> *m_surf_nx = nullptr, *m_surf_ny = nullptr;
  Real m_surf_distance = 0, m_l0 = 0;
  PetscInt m_surface_fallbacks = 0; ///< this rank's surface rows of the last assembly made p = 0 (surface_row)
  /// The surface row p_i + d_i n_i . grad p_i = 0 of owned particle i into e (returns its length);
  /// *diag and *rhs receive the diagonal and the right-hand side.
  std::size_t surface_row(const particles::ParticleStore &ps, const neighbors::NeighborList &nl, const wls::Stencils &st, const boundary::WallState &walls,
                          std::size_t i, Real inv_rho, Real rho0, Real gx, Real gy, RowEntry *e, Real *diag, Real *rhs);
  bool surface_unknown(const particles::ParticleStore &ps, const wls::Stencils &st, std::size_t i) const;
};

} // namespace cpm::ppe

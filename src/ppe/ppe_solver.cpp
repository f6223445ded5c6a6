/// \file ppe_solver.cpp
/// \brief PPE numbering, CSR assembly straight into MatMPIAIJ's storage (no copy), and the KSP solve.
#include <cpm/core/buffers.hpp>
#include <cpm/core/events.hpp>
#include <cpm/ppe/ppe_solver.hpp>
#include <algorithm>
#include <cassert>
#include <cstdint>
#include <cmath>
#include <string>

namespace cpm::ppe {

namespace {
/// Sorts a row's entries by column and sums entries of the same column (a dummy's wall met
/// again as a neighbour); returns the merged length. Insertion sort: the rows hold 20-40
/// entries and come nearly sorted (neighbours in cell order, rows numbered in the same order);
/// being stable, it also sums a column's duplicates in the order they were met.
std::size_t sort_and_merge(RowEntry *e, std::size_t n) noexcept
{
  for (std::size_t q = 1; q < n; ++q) {
    const RowEntry v = e[q];
    std::size_t p = q;
    for (; p > 0 && e[p - 1].col > v.col; --p) e[p] = e[p - 1];
    e[p] = v;
  }
  std::size_t m = 0;
  for (std::size_t q = 0; q < n; ++q) {
    if (m > 0 && e[m - 1].col == e[q].col) e[m - 1].val += e[q].val;
    else e[m++] = e[q];
  }
  return m;
}

/// Appends one row (sorted, merged) to the PPE matrix's split CSR a and to its sparsified
/// preconditioning matrix's p, each when given, in one pass: columns in [lo, hi) go to the local blocks
/// (renumbered from 0), the others to the off-process blocks, each in column order. In p,
/// off-diagonals with |value| < cut are lumped into the diagonal at column self, summed in the
/// order local entries first, then the off-process ones (a second pass, only in the rows at a
/// slab edge that drop any).
void append_row(const RowEntry *e, std::size_t n, PetscInt lo, PetscInt hi, SplitCsr *a, SplitCsr *p, PetscScalar cut, PetscInt self)
{
  assert(!p || self >= 0); // lumping needs the diagonal to take the sum
  std::size_t diag_at = SIZE_MAX;
  PetscScalar lumped = 0;
  bool off_dropped = false;
  for (std::size_t q = 0; q < n; ++q) {
    const PetscInt col = e[q].col;
    const PetscScalar v = e[q].val;
    const bool local = col >= lo && col < hi;
    if (a && local) a->dj.push_back(col - lo), a->da.push_back(v);
    else if (a) a->oj.push_back(col), a->oa.push_back(v);
    if (!p) continue;
    if (col == self) {
      diag_at = p->da.size();
    } else if (std::fabs(v) < cut) {
      if (local) lumped += v;
      off_dropped = off_dropped || !local;
      continue;
    }
    if (local) p->dj.push_back(col - lo), p->da.push_back(v);
    else p->oj.push_back(col), p->oa.push_back(v);
  }
  if (a) a->di.push_back((PetscInt)a->dj.size()), a->oi.push_back((PetscInt)a->oj.size());
  if (!p) return;
  for (std::size_t q = 0; q < n && off_dropped; ++q)
    if ((e[q].col < lo || e[q].col >= hi) && std::fabs(e[q].val) < cut) lumped += e[q].val;
  assert(diag_at != SIZE_MAX); // every row has its diagonal
  p->da[diag_at] += lumped;
  p->di.push_back((PetscInt)p->dj.size()), p->oi.push_back((PetscInt)p->oj.size());
}

/// The largest |value| of a row's off-diagonals, in four partial maxima (a single running
/// maximum is a chain of dependent instructions, and the maximum is the same in any order).
PetscScalar largest_off_diagonal(const RowEntry *e, std::size_t n, PetscInt self) noexcept
{
  PetscScalar m[4] = {0, 0, 0, 0};
  std::size_t q = 0;
  for (; q + 4 <= n; q += 4)
    for (int r = 0; r < 4; ++r) m[r] = std::max(m[r], e[q + r].col != self ? std::fabs(e[q + r].val) : PetscScalar(0));
  for (; q < n; ++q) m[0] = std::max(m[0], e[q].col != self ? std::fabs(e[q].val) : PetscScalar(0));
  return std::max(std::max(m[0], m[1]), std::max(m[2], m[3]));
}
} // namespace

PpeSolver::~PpeSolver()
{
  // Destruction is collective: every rank owns one solver and destroys it in the same scope.
  if (m_A) (void)MatDestroy(&m_A);
  if (m_op) (void)MatDestroy(&m_op);
  if (m_P) (void)MatDestroy(&m_P);
  if (m_b) (void)VecDestroy(&m_b);
  if (m_x) (void)VecDestroy(&m_x);
  if (m_ksp) (void)KSPDestroy(&m_ksp);
}

PetscErrorCode PpeSolver::setup(MPI_Comm comm)
{
  PetscFunctionBeginUser;
  m_comm = comm;
  // BoomerAMG defaults measured on the PPE (docs/performance.md): aggressive coarsening on the
  // first level and a strong threshold of 0.5 cut PCSetUp 2.7x on a 1,600-row tank at the same
  // iteration count; HMIS coarsening with extended+i interpolation truncated to 4 entries a row
  // cut it by another 30% in the splash of an overtopping, where Falgout's set-up is dearest.
  // Set only where the user has not, so the options database still wins.
  const char *defaults[][2] = {{"-ppe_pc_hypre_boomeramg_agg_nl", "1"},
                               {"-ppe_pc_hypre_boomeramg_strong_threshold", "0.5"},
                               {"-ppe_pc_hypre_boomeramg_coarsen_type", "HMIS"},
                               {"-ppe_pc_hypre_boomeramg_interp_type", "ext+i"},
                               {"-ppe_pc_hypre_boomeramg_P_max", "4"}};
  for (const auto &d : defaults) {
    PetscBool set;
    PetscCall(PetscOptionsHasName(nullptr, nullptr, d[0], &set));
    if (!set) PetscCall(PetscOptionsSetValue(nullptr, d[0], d[1]));
  }
  // One forward hybrid Gauss-Seidel sweep down and one backward up, instead of a symmetric sweep
  // each way: half the smoother work per V-cycle for the same iterations, -29% KSPSolve time on
  // T2 at l0 = 0.005 (docs/performance.md). GMRES does not need a symmetric preconditioner.
  // Left alone if the user chose any relaxation ("_all" would be overridden by down/up).
  PetscBool relax_set = PETSC_FALSE;
  for (const char *r : {"-ppe_pc_hypre_boomeramg_relax_type_all", "-ppe_pc_hypre_boomeramg_relax_type_down", "-ppe_pc_hypre_boomeramg_relax_type_up"}) {
    PetscBool set;
    PetscCall(PetscOptionsHasName(nullptr, nullptr, r, &set));
    relax_set = (PetscBool)(relax_set || set);
  }
  if (!relax_set) {
    PetscCall(PetscOptionsSetValue(nullptr, "-ppe_pc_hypre_boomeramg_relax_type_down", "SOR/Jacobi"));
    PetscCall(PetscOptionsSetValue(nullptr, "-ppe_pc_hypre_boomeramg_relax_type_up", "backward-SOR/Jacobi"));
  }
  PetscOptionsBegin(comm, "ppe_", "PPE preconditioner: reuse across steps, sparsified matrix", "PpeSolver");
  PetscCall(PetscOptionsInt("-pc_reuse_max", "steps one preconditioner set-up may serve (0: set up every step)", "PpeSolver::solve", m_reuse_max, &m_reuse_max,
                            nullptr));
  PetscCall(PetscOptionsReal("-pc_reuse_growth", "set up anew when the iterations exceed this factor times those of the set-up step", "PpeSolver::solve",
                             m_reuse_growth, &m_reuse_growth, nullptr));
  PetscCall(PetscOptionsReal("-pc_drop_tol", "precondition with the PPE matrix less its off-diagonals below this fraction of the row's largest (0: none dropped)",
                             "PpeSolver::assemble", m_drop_tol, &m_drop_tol, nullptr));
  const char *const operators[] = {"stencils", "assembled"};
  PetscInt which = (PetscInt)m_operator;
  PetscCall(PetscOptionsEList("-operator", "the operator the Krylov method multiplies by: the stencils' product, or the assembled matrix", "PpeSolver::assemble",
                              operators, 2, operators[which], &which, nullptr));
  m_operator = (Operator)which;
  PetscCall(PetscOptionsInt("-pc_drop_rest", "after the sparsified preconditioner fails, precondition with the whole matrix for this many steps", "PpeSolver::solve",
                            m_drop_rest, &m_drop_rest, nullptr));
  PetscOptionsEnd();
  PetscCall(PetscOptionsHasName(nullptr, "ppe_", "-ksp_view_mat", &m_view_mat));
  PetscCheck(m_reuse_max >= 0, comm, PETSC_ERR_ARG_OUTOFRANGE, "-ppe_pc_reuse_max must be >= 0 (steps), got %" PetscInt_FMT, m_reuse_max);
  PetscCheck(m_reuse_growth >= 1, comm, PETSC_ERR_ARG_OUTOFRANGE, "-ppe_pc_reuse_growth must be >= 1, got %g", (double)m_reuse_growth);
  PetscCheck(m_drop_tol >= 0 && m_drop_tol < 1, comm, PETSC_ERR_ARG_OUTOFRANGE, "-ppe_pc_drop_tol must be in [0, 1), got %g", (double)m_drop_tol);
  PetscCheck(m_drop_rest >= 0, comm, PETSC_ERR_ARG_OUTOFRANGE, "-ppe_pc_drop_rest must be >= 0 (steps), got %" PetscInt_FMT, m_drop_rest);
  PetscCall(create_ksp());
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode PpeSolver::create_ksp()
{
  PC pc;
  PetscFunctionBeginUser;
  PetscCall(KSPCreate(m_comm, &m_ksp));
  PetscCall(KSPSetOptionsPrefix(m_ksp, "ppe_"));
  PetscCall(KSPSetType(m_ksp, KSPGMRES));
  PetscCall(KSPSetTolerances(m_ksp, 1e-8, 1e-50, PETSC_DEFAULT, 500));
  PetscCall(KSPSetInitialGuessNonzero(m_ksp, PETSC_TRUE));
  PetscCall(KSPGetPC(m_ksp, &pc));
  PetscCall(PCSetType(pc, PCHYPRE));
  PetscCall(PCHYPRESetType(pc, "boomeramg"));
  PetscCall(KSPSetFromOptions(m_ksp));
  // hypre keeps its own copy of the matrix; any other preconditioner would keep using the
  // previous step's Mat, whose storage the next assembly overwrites (it is handed over uncopied)
  PCType type;
  PetscCall(PCGetType(pc, &type));
  PetscCheck(m_reuse_max == 0 || (type && std::string(type) == PCHYPRE), m_comm, PETSC_ERR_ARG_INCOMP,
             "-ppe_pc_reuse_max needs -ppe_pc_type hypre (got %s): other preconditioners would read the previous step's matrix after it is reassembled",
             type ? type : "none");
  m_ksp_fresh = true;
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode PpeSolver::number_rows(particles::ParticleStore &ps, const wls::Stencils &st, decomp::Halo &halo)
{
  PetscFunctionBeginUser;
  PetscInt n = 0;
  for (std::size_t i = 0; i < ps.n_owned; ++i) {
    const auto k = (Kind)ps.kind[i];
    const bool unknown = (k != Kind::dummy && !ps.free_surface[i] && st.order[i] == wls::order_second) || surface_unknown(ps, st, i);
    ps.row[i] = unknown ? n++ : -1;
  }
  m_n_local = n;
  PetscCallMPI(MPI_Scan(&n, &m_row_begin, 1, MPIU_INT, MPI_SUM, m_comm));
  m_row_begin -= n;
  for (std::size_t i = 0; i < ps.n_owned; ++i)
    if (ps.row[i] >= 0) ps.row[i] += m_row_begin;
  PetscCall(halo.update(ps.row));
  m_halo = &halo;
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode PpeSolver::assemble(const particles::ParticleStore &ps, const neighbors::NeighborList &nl, const wls::Stencils &st,
                                   const boundary::WallState &walls, const std::vector<Real> &source, const std::vector<Real> &inv_rho, Real rho0, Real gx,
                                   Real gy, WallRowMode wall_mode)
{
  PetscFunctionBeginUser;
  PetscCheck(st.lap.size() == nl.size(), PETSC_COMM_SELF, PETSC_ERR_ORDER, "PPE assembly needs the step's Laplacian stencils (released after the last assembly)");
  PetscCall(PetscLogEventBegin(events::ppe_assemble, 0, 0, 0, 0));
  // the previous matrix uses the arrays below as its storage: let it go first (the KSP keeps a
  // reference until the next KSPSetOperators; nothing reads it before that, and a reused
  // preconditioner is allowed only for hypre, which holds its own copy)
  PetscCall(destroy_matrices());
  m_in = {&ps, &nl, &st, &walls, &source, &inv_rho, rho0, gx, gy, wall_mode};
  m_csr.clear(), m_pcsr.clear();
  m_rhs.assign(m_n_local, 0.0);
  m_surface_fallbacks = 0;
  const bool sparsify = m_drop_tol > 0 && m_rest_left == 0;
  // the stencil product needs a preconditioner built from another matrix than the operator's
  // entries, and a dump of the operator needs them
  m_stencil_op = m_operator == Operator::stencils && sparsify && !m_view_mat && m_halo;
  // a row has at most its neighbours and its diagonal: room for that up front, so the local
  // block never grows by doubling while it is filled (only the part written becomes resident)
  const std::size_t bound = nl.size() + ps.n_owned;
  if (!m_stencil_op) reserve_fresh(m_csr.dj, bound), reserve_fresh(m_csr.da, bound);
  if (sparsify) reserve_fresh(m_pcsr.dj, bound), reserve_fresh(m_pcsr.da, bound);
  if (m_stencil_op) index_columns();
  const PetscInt col_lo = m_row_begin, col_hi = m_row_begin + m_n_local;
  // one row's entries, written by index: a row has at most its neighbours and its diagonal
  std::size_t longest = 0;
  for (std::size_t i = 0; i < ps.n_owned; ++i) longest = std::max(longest, nl.end(i) - nl.begin(i));
  if (m_rowbuf.size() < longest + 1) m_rowbuf.resize(longest + 1);
  RowEntry *const e = m_rowbuf.data();
  PetscInt r = 0;
  for (std::size_t i = 0; i < ps.n_owned; ++i) {
    if (ps.row[i] < 0) continue;
    bool laplacian;
    std::size_t len = row_entries(i, e, &m_rhs[r], &laplacian);
    len = sort_and_merge(e, len);
    // the preconditioner's row: off-diagonals below m_drop_tol times the row's largest are
    // lumped into the diagonal, so that the row sum stays
    const PetscInt self = ps.row[i];
    append_row(e, len, col_lo, col_hi, m_stencil_op ? nullptr : &m_csr, sparsify ? &m_pcsr : nullptr,
               sparsify ? m_drop_tol * largest_off_diagonal(e, len, self) : 0, self);
    if (m_stencil_op && !laplacian) {
      m_xrow.push_back(r);
      for (std::size_t q = 0; q < len; ++q) {
        const std::uint32_t j = particle_of_column(e[q].col);
        // a row's columns are its own particles' and its ghosts' rows, or the halo is too narrow
        PetscCheck(j != no_particle, PETSC_COMM_SELF, PETSC_ERR_PLIB, "PPE row of particle %" PetscInt64_FMT " reads column %" PetscInt_FMT ", which no owned or ghost particle holds",
                   (PetscInt64)ps.gid[i], e[q].col);
        m_xpart.push_back(j), m_xval.push_back(e[q].val);
      }
      m_xptr.push_back((PetscInt)m_xpart.size());
    }
    ++r;
  }
  if (m_last_local >= 0) {
    PetscInt changed = m_last_local != m_n_local, any = 0;
    PetscCallMPI(MPI_Allreduce(&changed, &any, 1, MPIU_INT, MPI_MAX, m_comm));
    // the number of unknowns changes as the free surface moves: a new KSP, as KSPReset does not
    // clear every preconditioner's inner solvers (GAMG's levels kept their old sizes and failed)
    if (any && !m_ksp_fresh) PetscCall(renew_ksp());
    m_resized = any != 0;
  }
  m_last_local = m_n_local;
  if (sparsify)
    PetscCall(MatCreateMPIAIJWithSplitArrays(m_comm, m_n_local, m_n_local, PETSC_DETERMINE, PETSC_DETERMINE, m_pcsr.di.data(), m_pcsr.dj.data(),
                                             m_pcsr.da.data(), m_pcsr.oi.data(), m_pcsr.oj.data(), m_pcsr.oa.data(), &m_P));
  if (m_stencil_op) {
    PetscCall(MatCreateShell(m_comm, m_n_local, m_n_local, PETSC_DETERMINE, PETSC_DETERMINE, this, &m_A));
    PetscCall(MatShellSetOperation(m_A, MATOP_MULT, (void (*)(void))stencil_mult));
  } else {
    PetscCall(MatCreateMPIAIJWithSplitArrays(m_comm, m_n_local, m_n_local, PETSC_DETERMINE, PETSC_DETERMINE, m_csr.di.data(), m_csr.dj.data(),
                                             m_csr.da.data(), m_csr.oi.data(), m_csr.oj.data(), m_csr.oa.data(), &m_A));
  }
  PetscCall(MatSetOptionsPrefix(m_A, "ppe_"));
  if (m_b) PetscCall(VecDestroy(&m_b));
  if (m_x) PetscCall(VecDestroy(&m_x));
  PetscCall(MatCreateVecs(m_A, &m_x, &m_b));
  PetscScalar *b;
  PetscCall(VecGetArray(m_b, &b));
  std::copy(m_rhs.begin(), m_rhs.end(), b);
  PetscCall(VecRestoreArray(m_b, &b));
  release(m_rhs);
  PetscCall(PetscLogEventEnd(events::ppe_assemble, 0, 0, 0, 0));
  PetscFunctionReturn(PETSC_SUCCESS);
}

std::size_t PpeSolver::row_entries(std::size_t i, RowEntry *e, Real *rhs_out, bool *laplacian)
{
  const particles::ParticleStore &ps = *m_in.ps;
  const neighbors::NeighborList &nl = *m_in.nl;
  const wls::Stencils &st = *m_in.st;
  const boundary::WallState &walls = *m_in.walls;
  const Real inv_rho = (*m_in.inv_rho)[i], rho0 = m_in.rho0, gx = m_in.gx, gy = m_in.gy;
  std::size_t len = 0;
  Real diag = 0, rhs = -(*m_in.source)[i];
  Real ex, ey; // g - a of this row's body (a wall on the paddle), for the Neumann terms
  walls.effective_gravity(ps.body[i], gx, gy, &ex, &ey);
  *laplacian = false;
  if (m_surf_nx && ps.free_surface[i] && (Kind)ps.kind[i] == Kind::fluid) {
    len = surface_row(ps, nl, st, walls, i, inv_rho, rho0, gx, gy, e, &diag, &rhs);
  } else if (m_in.wall_mode.extrapolate && (Kind)ps.kind[i] == Kind::wall) {
    // scaled like a Laplacian row (about 8 / (rho l0^2)) so the system stays balanced for AMG
    const Real radius = m_in.wall_mode.radius;
    Real wsum = 0, scale = 0;
    for (std::size_t k = nl.begin(i); k < nl.end(i); ++k) scale = std::max(scale, std::fabs(st.lap[k] * inv_rho));
    for (std::size_t k = nl.begin(i); k < nl.end(i); ++k) {
      const std::size_t j = nl[k];
      if ((Kind)ps.kind[j] != Kind::fluid) continue;
      wsum += wls::weight(wls::Weight::mps, dist(ps.x[j] - ps.x[i], ps.y[j] - ps.y[i]), radius);
    }
    scale = scale > 0 ? 4 * scale : 1.0;
    rhs = 0;
    for (std::size_t k = nl.begin(i); k < nl.end(i) && wsum > 0; ++k) {
      const std::size_t j = nl[k];
      if ((Kind)ps.kind[j] != Kind::fluid) continue;
      const Real w = scale * wls::weight(wls::Weight::mps, dist(ps.x[j] - ps.x[i], ps.y[j] - ps.y[i]), radius) / wsum;
      rhs += w * rho0 * (ex * (ps.x[i] - ps.x[j]) + ey * (ps.y[i] - ps.y[j]));
      if (ps.row[j] >= 0) e[len++] = {ps.row[j], -w};
    }
    diag = scale;
  } else {
    // an entry the stencil's mask excludes has weight 0 and so a zero coefficient
    *laplacian = true;
    for (std::size_t k = nl.begin(i); k < nl.end(i); ++k) {
      if (st.lap[k] == 0) continue;
      const std::size_t j = nl[k];
      const Real L = st.lap[k] * inv_rho;
      diag += L;
      if ((Kind)ps.kind[j] == Kind::dummy) {
        const std::ptrdiff_t w = walls.wall_of[j];
        Real dx_, dy_;
        walls.effective_gravity(ps.body[j], gx, gy, &dx_, &dy_);
        rhs += L * rho0 * (dx_ * (ps.x[j] - ps.x[w]) + dy_ * (ps.y[j] - ps.y[w]));
        if (ps.row[w] >= 0) e[len++] = {ps.row[w], -L};
      } else if (ps.row[j] >= 0) {
        e[len++] = {ps.row[j], -L};
      }
    }
  }
  e[len++] = {ps.row[i], diag};
  *rhs_out = rhs;
  return len;
}

void PpeSolver::index_columns()
{
  const particles::ParticleStore &ps = *m_in.ps;
  m_row_part.resize(m_n_local);
  for (std::size_t i = 0; i < ps.n_owned; ++i)
    if (ps.row[i] >= 0) m_row_part[ps.row[i] - m_row_begin] = (std::uint32_t)i;
  m_ghost_rows.clear();
  for (std::size_t j = ps.n_owned; j < ps.size(); ++j)
    if (ps.row[j] >= 0) m_ghost_rows.emplace_back(ps.row[j], (std::uint32_t)j);
  std::sort(m_ghost_rows.begin(), m_ghost_rows.end());
  m_xrow.clear(), m_xpart.clear(), m_xval.clear();
  m_xptr.assign(1, 0);
}

std::uint32_t PpeSolver::particle_of_column(PetscInt col) const
{
  if (col >= m_row_begin && col < m_row_begin + m_n_local) return m_row_part[col - m_row_begin];
  const auto it = std::lower_bound(m_ghost_rows.begin(), m_ghost_rows.end(), std::make_pair(col, (std::uint32_t)0));
  return it != m_ghost_rows.end() && it->first == col ? it->second : no_particle;
}

PetscErrorCode PpeSolver::unknowns_by_particle(const particles::ParticleStore &ps, Vec x, std::vector<Real> &q) const
{
  const PetscScalar *xa;
  PetscFunctionBeginUser;
  q.assign(ps.size(), 0.0);
  PetscCall(VecGetArrayRead(x, &xa));
  for (std::size_t i = 0; i < ps.n_owned; ++i)
    if (ps.row[i] >= 0) q[i] = xa[ps.row[i] - m_row_begin];
  PetscCall(VecRestoreArrayRead(x, &xa));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode PpeSolver::complete_by_particle(const particles::ParticleStore &ps, decomp::Halo &halo, const boundary::WallState &walls, Real rho, Real gx,
                                               Real gy, std::vector<Real> &p) const
{
  PetscFunctionBeginUser;
  PetscCall(halo.update({&p}));
  for (std::size_t i = 0; i < ps.size(); ++i)
    if ((Kind)ps.kind[i] == Kind::dummy) p[i] = walls.dummy_value(ps, p, i, rho, gx, gy);
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode PpeSolver::stencil_mult(Mat shell, Vec x, Vec y)
{
  PpeSolver *self;
  PetscScalar *ya;
  PetscFunctionBeginUser;
  PetscCall(MatShellGetContext(shell, &self));
  const particles::ParticleStore &ps = *self->m_in.ps;
  const neighbors::NeighborList &nl = *self->m_in.nl;
  const wls::Coef *const lap = self->m_in.st->lap.data();
  const Real *const inv_rho = self->m_in.inv_rho->data();
  const PetscInt begin = self->m_row_begin;
  std::vector<Real> &q = self->m_q;
  // the operand by particle: the unknowns' values, 0 on the others (p = 0 there), a dummy its
  // wall's (the hydrostatic offset is on the right-hand side: rho 0)
  PetscCall(self->unknowns_by_particle(ps, x, q));
  PetscCall(self->complete_by_particle(ps, *self->m_halo, *self->m_in.walls, 0, 0, 0, q));
  PetscCall(VecGetArray(y, &ya));
  std::size_t t = 0, entries = 0;
  const std::size_t n_stored = self->m_xrow.size();
  for (std::size_t i = 0; i < ps.n_owned; ++i) {
    if (ps.row[i] < 0) continue;
    const PetscInt r = ps.row[i] - begin;
    Real s = 0;
    if (t < n_stored && self->m_xrow[t] == r) {
      for (PetscInt m = self->m_xptr[t]; m < self->m_xptr[t + 1]; ++m) s += self->m_xval[m] * q[self->m_xpart[m]];
      ya[r] = s, ++t;
      continue;
    }
    // four partial sums: one running sum is a chain of dependent additions, a row's whole cost
    const Real qi = q[i];
    const std::size_t e = nl.end(i);
    Real s1 = 0, s2 = 0, s3 = 0;
    std::size_t k = nl.begin(i);
    for (; k + 4 <= e; k += 4) {
      s += lap[k] * (qi - q[nl[k]]), s1 += lap[k + 1] * (qi - q[nl[k + 1]]);
      s2 += lap[k + 2] * (qi - q[nl[k + 2]]), s3 += lap[k + 3] * (qi - q[nl[k + 3]]);
    }
    for (; k < e; ++k) s += lap[k] * (qi - q[nl[k]]);
    ya[r] = inv_rho[i] * ((s + s1) + (s2 + s3));
    entries += e - nl.begin(i);
  }
  PetscCall(VecRestoreArray(y, &ya));
  PetscCall(PetscLogFlops(3.0 * (PetscLogDouble)entries + 2.0 * (PetscLogDouble)self->m_xpart.size()));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode PpeSolver::assemble_operator()
{
  PetscFunctionBeginUser;
  if (!m_stencil_op) PetscFunctionReturn(PETSC_SUCCESS);
  const particles::ParticleStore &ps = *m_in.ps;
  PetscCheck(m_in.st->lap.size() == m_in.nl->size(), PETSC_COMM_SELF, PETSC_ERR_ORDER, "assembling the PPE operator needs the step's Laplacian stencils");
  PetscCall(PetscLogEventBegin(events::ppe_assemble, 0, 0, 0, 0));
  // the same rows as the assembly's, so the same matrix as -ppe_operator assembled's; the
  // surface rows' fall-backs were counted once already
  const PetscInt fallbacks = m_surface_fallbacks;
  m_csr.clear();
  reserve_fresh(m_csr.dj, m_in.nl->size() + ps.n_owned), reserve_fresh(m_csr.da, m_in.nl->size() + ps.n_owned);
  RowEntry *const e = m_rowbuf.data();
  Real rhs;
  for (std::size_t i = 0; i < ps.n_owned; ++i) {
    if (ps.row[i] < 0) continue;
    bool laplacian;
    const std::size_t len = sort_and_merge(e, row_entries(i, e, &rhs, &laplacian));
    append_row(e, len, m_row_begin, m_row_begin + m_n_local, &m_csr, nullptr, 0, ps.row[i]);
  }
  m_surface_fallbacks = fallbacks;
  // the KSP may hold the shell until its next KSPSetOperators: it stays valid (its rows are kept)
  PetscCall(MatDestroy(&m_A));
  PetscCall(MatCreateMPIAIJWithSplitArrays(m_comm, m_n_local, m_n_local, PETSC_DETERMINE, PETSC_DETERMINE, m_csr.di.data(), m_csr.dj.data(), m_csr.da.data(),
                                           m_csr.oi.data(), m_csr.oj.data(), m_csr.oa.data(), &m_A));
  PetscCall(MatSetOptionsPrefix(m_A, "ppe_"));
  m_stencil_op = false;
  PetscCall(PetscLogEventEnd(events::ppe_assemble, 0, 0, 0, 0));
  PetscFunctionReturn(PETSC_SUCCESS);
}

bool PpeSolver::surface_unknown(const particles::ParticleStore &ps, const wls::Stencils &st, std::size_t i) const
{
  return m_surf_nx && (Kind)ps.kind[i] == Kind::fluid && ps.free_surface[i] && st.order[i] != wls::order_none && ((*m_surf_nx)[i] != 0 || (*m_surf_ny)[i] != 0);
}

std::size_t PpeSolver::surface_row(const particles::ParticleStore &ps, const neighbors::NeighborList &nl, const wls::Stencils &st,
                                   const boundary::WallState &walls, std::size_t i, Real inv_rho, Real rho0, Real gx, Real gy, RowEntry *e, Real *diag,
                                   Real *rhs)
{
  // p_i + d n . sum_j g_ij (p_j - p_i) = 0 with c_ij = d n . g_ij: p_i (1 - sum c) + sum c p_j = 0,
  // a dummy's p_j its wall's plus the hydrostatic offset (as in the Laplacian rows). Scaled like a
  // lattice Laplacian row, about 8 / (rho l0^2), so that the system stays balanced for AMG.
  const Real d = m_surf_distance, nx = (*m_surf_nx)[i], ny = (*m_surf_ny)[i];
  const Real s = 8 * inv_rho / (m_l0 * m_l0);
  std::size_t len = 0;
  Real sum_c = 0, b = 0;
  for (std::size_t k = nl.begin(i); k < nl.end(i); ++k) {
    const Real c = d * (nx * st.gx[k] + ny * st.gy[k]);
    if (c == 0) continue;
    const std::size_t j = nl[k];
    sum_c += c;
    if ((Kind)ps.kind[j] == Kind::dummy) {
      const std::ptrdiff_t w = walls.wall_of[j];
      if (w < 0 || ps.free_surface[w]) continue; // a dry wall's dummy is air (and inactive: c = 0 already)
      b -= c * walls.dummy_offset(ps, j, w, rho0, gx, gy);
      if (ps.row[w] >= 0) e[len++] = {ps.row[w], s * c};
    } else if (ps.row[j] >= 0) {
      e[len++] = {ps.row[j], s * c};
    }
  }
  // sum c > 0: the centre's own value raises n . grad p, so the fit's data lie mostly beyond the
  // particle along n (a splash, a bad normal) and there is nothing inward to extrapolate from;
  // the paper's p = 0, counted
  if (!(sum_c <= 0)) len = 0, sum_c = 0, b = 0, ++m_surface_fallbacks;
  *diag = s * (1 - sum_c), *rhs = s * b;
  return len;
}

PetscErrorCode PpeSolver::release_system()
{
  PetscFunctionBeginUser;
  PetscCall(release_solved_system());
  if (m_reuse_max == 0 && !m_ksp_fresh) PetscCall(renew_ksp());
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode PpeSolver::release_solved_system()
{
  PetscFunctionBeginUser;
  if (m_reuse_max > 0) PetscFunctionReturn(PETSC_SUCCESS);
  PetscCall(destroy_matrices());
  PetscCall(VecDestroy(&m_b));
  PetscCall(VecDestroy(&m_x));
  if (m_ksp && !m_ksp_fresh) PetscCall(KSPReset(m_ksp));
  release(m_q), release(m_xrow), release(m_xptr), release(m_xpart), release(m_xval), release(m_row_part), release(m_ghost_rows);
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode PpeSolver::destroy_matrices()
{
  PetscFunctionBeginUser;
  PetscCall(MatDestroy(&m_op)); // each a no-op on a null matrix
  PetscCall(MatDestroy(&m_A));
  PetscCall(MatDestroy(&m_P));
  m_stencil_op = false;
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode PpeSolver::renew_ksp()
{
  PetscFunctionBeginUser;
  PetscCall(KSPDestroy(&m_ksp));
  PetscCall(create_ksp());
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode PpeSolver::load_guess(const particles::ParticleStore &ps)
{
  PetscScalar *xa;
  PetscFunctionBeginUser;
  PetscCall(VecGetArray(m_x, &xa));
  for (std::size_t i = 0; i < ps.n_owned; ++i)
    if (ps.row[i] >= 0) xa[ps.row[i] - m_row_begin] = ps.p[i];
  PetscCall(VecRestoreArray(m_x, &xa));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode PpeSolver::solve_again(const particles::ParticleStore &ps, Mat pmat, PetscBool error_if_not_converged, PetscInt *wasted, KSPConvergedReason *reason)
{
  PetscInt its;
  PetscFunctionBeginUser;
  // from the same guess as the failed attempt, with a preconditioner set up afresh on pmat
  PetscCall(KSPGetIterationNumber(m_ksp, &its));
  *wasted += its;
  PetscCall(load_guess(ps));
  PetscCall(KSPSetReusePreconditioner(m_ksp, PETSC_FALSE));
  PetscCall(KSPSetErrorIfNotConverged(m_ksp, error_if_not_converged));
  PetscCall(KSPSetOperators(m_ksp, op(), pmat)); // marks the operators changed, so PCSetUp runs
  PetscCall(KSPSolve(m_ksp, m_b, m_x));
  PetscCall(KSPGetConvergedReason(m_ksp, reason));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode PpeSolver::solve(particles::ParticleStore &ps, SolveStats *stats)
{
  PetscFunctionBeginUser;
  PetscCall(PetscLogEventBegin(events::ppe_solve, 0, 0, 0, 0));
  PetscCall(load_guess(ps));
  PetscCall(KSPSetOperators(m_ksp, op(), pmat()));
  // the same decision on every rank: m_resized and the iteration counts are global
  bool reuse = m_reuse_max > 0 && !m_resized && m_reused < m_reuse_max && m_setup_its > 0;
  PetscCall(KSPSetReusePreconditioner(m_ksp, reuse ? PETSC_TRUE : PETSC_FALSE));
  stats->reuse_fallback = false, stats->pmat_fallback = false;
  stats->stencil_operator = m_stencil_op; // a fall-back below may assemble it
  PetscInt max_it;
  PetscBool error_if;
  PetscCall(KSPGetTolerances(m_ksp, nullptr, nullptr, nullptr, &max_it));
  PetscCall(KSPGetErrorIfNotConverged(m_ksp, &error_if));
  // a failure with a reused or a sparsified preconditioner is retried below, not an error yet
  // (the sparsified matrix's fallback only where it is the preconditioner's: not for the study's
  // blend preconditioned from itself)
  const bool sparsified = m_P && pmat() == m_P;
  const bool guarded = reuse || sparsified;
  if (guarded) PetscCall(KSPSetErrorIfNotConverged(m_ksp, PETSC_FALSE));
  if (reuse) {
    // an old hierarchy may serve the new matrix badly: cap its iterations at what a fresh set-up
    // is expected to need times the growth factor, then fall back to a fresh one
    PetscCall(KSPSetTolerances(m_ksp, PETSC_DEFAULT, PETSC_DEFAULT, PETSC_DEFAULT, std::min(max_it, (PetscInt)std::ceil(m_reuse_growth * m_setup_its))));
  }
  m_ksp_fresh = false; // set up from here on, even if the solve fails
  PetscCall(KSPSolve(m_ksp, m_b, m_x));
  PetscCall(KSPGetConvergedReason(m_ksp, &stats->reason));
  if (reuse) PetscCall(KSPSetTolerances(m_ksp, PETSC_DEFAULT, PETSC_DEFAULT, PETSC_DEFAULT, max_it));
  PetscInt wasted = 0; // iterations of attempts that were given up
  if (reuse && stats->reason < 0) {
    // a stale preconditioner is no reason to fail: once more with a fresh one
    stats->reuse_fallback = true, reuse = false;
    PetscCall(PetscInfo(m_ksp, "PPE with a reused preconditioner: %s; set up anew and solve again\n", KSPConvergedReasons[stats->reason]));
    PetscCall(solve_again(ps, pmat(), sparsified ? PETSC_FALSE : error_if, &wasted, &stats->reason));
  }
  if (m_rest_left > 0) --m_rest_left;
  if (sparsified && stats->reason < 0) {
    // the dropped couplings mattered for this system: precondition with the whole matrix, now
    // and for the next m_drop_rest steps (the system changes little from step to step, and each
    // failed attempt costs a solve)
    stats->pmat_fallback = true, m_rest_left = m_drop_rest;
    PetscCall(PetscInfo(m_ksp, "PPE preconditioned by the sparsified matrix: %s; solve again with the whole matrix, and so for the next %" PetscInt_FMT " steps\n",
                        KSPConvergedReasons[stats->reason], m_drop_rest));
    PetscCall(assemble_operator());
    PetscCall(solve_again(ps, m_A, error_if, &wasted, &stats->reason));
  }
  if (guarded) PetscCall(KSPSetErrorIfNotConverged(m_ksp, error_if));
  PetscCall(KSPGetIterationNumber(m_ksp, &stats->iterations));
  stats->iterations += wasted;
  stats->reused = reuse;
  if (!reuse) m_setup_its = std::max<PetscInt>(1, stats->iterations - wasted), m_reused = 0;
  else ++m_reused;
  PetscCall(KSPGetResidualNorm(m_ksp, &stats->residual));
  PetscCall(MatGetSize(m_A, &stats->rows_global, nullptr));
  stats->resized = m_resized;
  const PetscScalar *xr;
  PetscCall(VecGetArrayRead(m_x, &xr));
  for (std::size_t i = 0; i < ps.n_owned; ++i) ps.p[i] = ps.row[i] >= 0 ? xr[ps.row[i] - m_row_begin] : 0.0;
  PetscCall(VecRestoreArrayRead(m_x, &xr));
  PetscCall(PetscLogEventEnd(events::ppe_solve, 0, 0, 0, 0));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode PpeSolver::apply(const particles::ParticleStore &ps, const std::vector<Real> &field, std::vector<Real> &result)
{
  Vec in, out;
  PetscScalar *a;
  const PetscScalar *c;
  PetscFunctionBeginUser;
  PetscCall(MatCreateVecs(m_A, &in, &out));
  PetscCall(VecGetArray(in, &a));
  for (std::size_t i = 0; i < ps.n_owned; ++i)
    if (ps.row[i] >= 0) a[ps.row[i] - m_row_begin] = field[i];
  PetscCall(VecRestoreArray(in, &a));
  PetscCall(MatMult(op(), in, out));
  result.assign(ps.n_owned, 0.0);
  PetscCall(VecGetArrayRead(out, &c));
  for (std::size_t i = 0; i < ps.n_owned; ++i)
    if (ps.row[i] >= 0) result[i] = c[ps.row[i] - m_row_begin];
  PetscCall(VecRestoreArrayRead(out, &c));
  PetscCall(VecDestroy(&in));
  PetscCall(VecDestroy(&out));
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace cpm::ppe

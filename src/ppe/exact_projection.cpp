/// \file exact_projection.cpp
/// \brief Study instrument: the PPE's fluid rows blended towards the exact projection, L -> D G.
///
/// The CPM Laplacian L is not the product of the CPM divergence D and gradient G, so the
/// corrected velocity keeps a divergence (L - D G) p / rho * dt, which the next step projects
/// again (docs/validation.md section 5). Here the product is blended in: applied matrix-free
/// (the gradient of the iterate at the fluid, a halo update, its divergence at the fluid rows;
/// preconditioned from L), or, when the preconditioner is to be built from the blend itself (a
/// direct solve of the near-singular D G at c = 1), formed with PETSc's MatMatMult, whose rows
/// reach two stencils out, past the halo (PETSc fetches the remote rows of G). A study.
#include <cpm/core/events.hpp>
#include <cpm/ppe/ppe_solver.hpp>
#include <algorithm>

namespace cpm::ppe {

namespace {
inline bool is_fluid(const particles::ParticleStore &ps, std::size_t j) { return (Kind)ps.kind[j] == Kind::fluid; }

/// A distributed AIJ matrix with room for `per_row` entries a row in each block (a study: the
/// preallocation is generous, not exact).
PetscErrorCode create_aij(MPI_Comm comm, PetscInt rows, PetscInt cols, PetscInt per_row, Mat *m)
{
  PetscFunctionBeginUser;
  PetscCall(MatCreate(comm, m));
  PetscCall(MatSetSizes(*m, rows, cols, PETSC_DETERMINE, PETSC_DETERMINE));
  PetscCall(MatSetType(*m, MATAIJ));
  PetscCall(MatSeqAIJSetPreallocation(*m, per_row, nullptr));
  PetscCall(MatMPIAIJSetPreallocation(*m, per_row, nullptr, per_row, nullptr));
  PetscCall(MatSetOption(*m, MAT_NEW_NONZERO_ALLOCATION_ERR, PETSC_FALSE));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode assemble_all(Mat m)
{
  PetscFunctionBeginUser;
  PetscCall(MatAssemblyBegin(m, MAT_FINAL_ASSEMBLY));
  PetscCall(MatAssemblyEnd(m, MAT_FINAL_ASSEMBLY));
  PetscFunctionReturn(PETSC_SUCCESS);
}

/// The velocities the corrector changes (every fluid particle), numbered globally in the owned
/// order, ghosts through the halo; -1 elsewhere. *n_local: the owned fluid count.
PetscErrorCode number_fluid(MPI_Comm comm, const particles::ParticleStore &ps, decomp::Halo &halo, std::vector<PetscInt> &col, PetscInt *n_local)
{
  PetscInt nf = 0, first = 0;
  PetscFunctionBeginUser;
  col.assign(ps.size(), -1);
  for (std::size_t i = 0; i < ps.n_owned; ++i)
    if (is_fluid(ps, i)) col[i] = nf++;
  PetscCallMPI(MPI_Scan(&nf, &first, 1, MPIU_INT, MPI_SUM, comm));
  first -= nf;
  for (std::size_t i = 0; i < ps.n_owned; ++i)
    if (col[i] >= 0) col[i] += first;
  PetscCall(halo.update(col));
  *n_local = nf;
  PetscFunctionReturn(PETSC_SUCCESS);
}
} // namespace

PetscErrorCode PpeSolver::study_gradient(const particles::ParticleStore &ps, const neighbors::NeighborList &nl, const wls::Stencils &st,
                                         const boundary::WallState &walls, Real rho0, Real gx, Real gy, PetscInt n_fluid, PetscInt per_row, Mat G[2], Vec g0[2])
{
  PetscFunctionBeginUser;
  // the corrector's gradient at each owned fluid particle as an affine map of the unknowns, with
  // the pressure rules of the solve and of dummy_pressure: p = 0 where there is no unknown; a
  // dummy is its wall's pressure plus the hydrostatic offset, whose share goes to g0
  for (int d = 0; d < 2; ++d) {
    PetscCall(create_aij(m_comm, n_fluid, m_n_local, per_row, &G[d]));
    PetscCall(MatCreateVecs(G[d], nullptr, &g0[d]));
  }
  for (std::size_t k = 0; k < ps.n_owned; ++k) {
    if (!is_fluid(ps, k)) continue;
    const PetscInt grow = m_fluid_col[k];
    for (std::size_t q = nl.begin(k); q < nl.end(k); ++q) {
      const std::size_t j = nl[q];
      const PetscScalar coef[2] = {st.gx[q], st.gy[q]};
      if (coef[0] == 0 && coef[1] == 0) continue;
      PetscInt col = ps.row[j];
      Real offset = 0;
      if ((Kind)ps.kind[j] == Kind::dummy) {
        const std::ptrdiff_t w = walls.wall_of[j];
        col = -1;
        if (w >= 0 && !ps.free_surface[w]) {
          Real ex, ey;
          walls.effective_gravity(ps.body[j], gx, gy, &ex, &ey);
          offset = rho0 * (ex * (ps.x[j] - ps.x[w]) + ey * (ps.y[j] - ps.y[w]));
          col = ps.row[w];
        }
      }
      for (int d = 0; d < 2; ++d) {
        if (col >= 0) PetscCall(MatSetValue(G[d], grow, col, coef[d], ADD_VALUES));
        if (offset != 0) PetscCall(VecSetValue(g0[d], grow, coef[d] * offset, ADD_VALUES));
        if (ps.row[k] >= 0) PetscCall(MatSetValue(G[d], grow, ps.row[k], -coef[d], ADD_VALUES));
      }
    }
  }
  for (int d = 0; d < 2; ++d) {
    PetscCall(assemble_all(G[d]));
    PetscCall(VecAssemblyBegin(g0[d]));
    PetscCall(VecAssemblyEnd(g0[d]));
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode PpeSolver::study_divergence(const particles::ParticleStore &ps, const neighbors::NeighborList &nl, const wls::Stencils &st,
                                           const std::vector<std::uint8_t> &active, PetscInt n_fluid, PetscInt per_row, Mat D[2])
{
  PetscFunctionBeginUser;
  // the divergence at each fluid PPE row over the velocities the corrector changes (a solid's is
  // its body's); the centre's own velocity enters with minus the coefficients' sum
  for (int d = 0; d < 2; ++d) PetscCall(create_aij(m_comm, m_n_local, n_fluid, per_row, &D[d]));
  for (std::size_t i = 0; i < ps.n_owned; ++i) {
    if (ps.row[i] < 0 || !is_fluid(ps, i)) continue;
    PetscScalar centre[2] = {0, 0};
    for (std::size_t q = nl.begin(i); q < nl.end(i); ++q) {
      if (!active[q]) continue;
      const std::size_t j = nl[q];
      const PetscScalar coef[2] = {st.gx[q], st.gy[q]};
      for (int d = 0; d < 2; ++d) {
        centre[d] += coef[d];
        if (is_fluid(ps, j)) PetscCall(MatSetValue(D[d], ps.row[i], m_fluid_col[j], coef[d], ADD_VALUES));
      }
    }
    for (int d = 0; d < 2; ++d) PetscCall(MatSetValue(D[d], ps.row[i], m_fluid_col[i], -centre[d], ADD_VALUES));
  }
  for (int d = 0; d < 2; ++d) PetscCall(assemble_all(D[d]));
  PetscFunctionReturn(PETSC_SUCCESS);
}

void PpeSolver::study_virtual_share(const particles::ParticleStore &ps, const neighbors::NeighborList &nl, const wls::Stencils &st,
                                    const std::vector<std::uint8_t> &active, const boundary::WallState &walls, Real gx, Real gy)
{
  // The source's divergence saw the solids at the virtual predictor v_w + g dt (fix 1, a device of
  // the Laplacian PPE); the exact projection aims at the divergence with the solids at their
  // velocity at the step's end, v_w + a dt, so the share (g - a) . (gx_ij, gy_ij) of each solid
  // neighbour is taken off the source.
  m_virtual.assign(ps.n_owned, 0.0);
  for (std::size_t i = 0; i < ps.n_owned; ++i) {
    if (ps.row[i] < 0 || !is_fluid(ps, i)) continue;
    for (std::size_t q = nl.begin(i); q < nl.end(i); ++q) {
      const std::size_t j = nl[q];
      if (!active[q] || is_fluid(ps, j)) continue;
      Real ex, ey;
      walls.effective_gravity(ps.body[j], gx, gy, &ex, &ey);
      m_virtual[i] += st.gx[q] * ex + st.gy[q] * ey;
    }
  }
}

PetscErrorCode PpeSolver::study_apply_dg(std::vector<Real> &p, bool offsets, std::vector<Real> &out)
{
  const Shell &k = m_shell;
  const particles::ParticleStore &ps = *k.ps;
  const neighbors::NeighborList &nl = *k.nl;
  const wls::Stencils &st = *k.st;
  PetscFunctionBeginUser;
  // p holds the unknowns' values at the owned particles (0 elsewhere): the ghosts' from their
  // owners, then the dummies' through their walls (their hydrostatic offsets only if asked: the
  // operator is the linear part, the offsets go to the right-hand side)
  PetscCall(complete_by_particle(ps, *k.halo, *k.walls, offsets ? k.rho0 : 0, k.gx, k.gy, p)); // rho 0: no offset
  m_sgx.assign(ps.size(), 0.0), m_sgy.assign(ps.size(), 0.0);
  for (std::size_t i = 0; i < ps.n_owned; ++i)
    if (m_dg_needed[i]) st.gradient(nl, p, i, &m_sgx[i], &m_sgy[i]);
  PetscCall(k.halo->update({&m_sgx, &m_sgy}));
  out.assign(m_n_local, 0.0);
  for (std::size_t i = 0; i < ps.n_owned; ++i) {
    if (ps.row[i] < 0 || !is_fluid(ps, i) || m_blend[ps.row[i] - m_row_begin] == 0) continue; // an unblended row takes none of it
    Real div = 0;
    for (std::size_t q = nl.begin(i); q < nl.end(i); ++q) {
      if (!(*k.active)[q]) continue;
      const std::size_t j = nl[q];
      const bool moves = is_fluid(ps, j); // a solid's velocity is not corrected
      div += st.gx[q] * ((moves ? m_sgx[j] : 0) - m_sgx[i]) + st.gy[q] * ((moves ? m_sgy[j] : 0) - m_sgy[i]);
    }
    out[ps.row[i] - m_row_begin] = div;
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode PpeSolver::study_blend_mult(Mat shell, Vec x, Vec y)
{
  PpeSolver *self;
  PetscScalar *ya;
  PetscFunctionBeginUser;
  PetscCall(MatShellGetContext(shell, &self));
  const particles::ParticleStore &ps = *self->m_shell.ps;
  PetscCall(MatMult(self->m_A, x, y));
  PetscCall(self->unknowns_by_particle(ps, x, self->m_sp));
  PetscCall(self->study_apply_dg(self->m_sp, false, self->m_sdg));
  PetscCall(VecGetArray(y, &ya));
  for (std::size_t i = 0; i < ps.n_owned; ++i) {
    if (ps.row[i] < 0 || !is_fluid(ps, i)) continue;
    const PetscInt r = ps.row[i] - self->m_row_begin;
    const Real c = self->m_blend[r];
    if (c != 0) ya[r] = (1 - c) * ya[r] - c * self->m_sdg[r] / self->m_shell.rho0;
  }
  PetscCall(VecRestoreArray(y, &ya));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode PpeSolver::study_assembled_blend(const particles::ParticleStore &ps, const neighbors::NeighborList &nl, const wls::Stencils &st,
                                                const std::vector<std::uint8_t> &active, const boundary::WallState &walls, Real rho0, Real gx, Real gy,
                                                Real c, decomp::Halo &halo, std::vector<Real> &dg0)
{
  PetscFunctionBeginUser;
  PetscInt nf = 0;
  PetscCall(number_fluid(m_comm, ps, halo, m_fluid_col, &nf));
  std::size_t longest = 1;
  for (std::size_t i = 0; i < ps.n_owned; ++i) longest = std::max(longest, nl.end(i) - nl.begin(i) + 1);
  Mat G[2], D[2], DG[2];
  Vec g0[2], t, scale;
  PetscCall(study_gradient(ps, nl, st, walls, rho0, gx, gy, nf, (PetscInt)longest, G, g0));
  PetscCall(study_divergence(ps, nl, st, active, nf, (PetscInt)longest, D));
  for (int d = 0; d < 2; ++d) PetscCall(MatMatMult(D[d], G[d], MAT_INITIAL_MATRIX, PETSC_DEFAULT, &DG[d]));
  PetscCall(MatAXPY(DG[0], 1.0, DG[1], DIFFERENT_NONZERO_PATTERN));
  PetscCall(MatCreateVecs(m_A, nullptr, &t));
  PetscCall(MatMult(D[0], g0[0], t));
  PetscCall(MatMultAdd(D[1], g0[1], t, t));
  const PetscScalar *ta;
  PetscCall(VecGetArrayRead(t, &ta));
  dg0.assign(ta, ta + m_n_local);
  PetscCall(VecRestoreArrayRead(t, &ta));
  // the fluid rows scaled by 1 - c, then -c (D G) / rho added
  PetscScalar *sa;
  PetscCall(VecDuplicate(t, &scale));
  PetscCall(VecGetArray(scale, &sa));
  for (std::size_t i = 0; i < ps.n_owned; ++i)
    if (ps.row[i] >= 0) sa[ps.row[i] - m_row_begin] = is_fluid(ps, i) ? 1 - c : 1;
  PetscCall(VecRestoreArray(scale, &sa));
  PetscCall(MatDuplicate(m_A, MAT_COPY_VALUES, &m_op));
  PetscCall(MatDiagonalScale(m_op, scale, nullptr));
  PetscCall(MatAXPY(m_op, -c / rho0, DG[0], DIFFERENT_NONZERO_PATTERN));
  for (int d = 0; d < 2; ++d) {
    PetscCall(MatDestroy(&G[d]));
    PetscCall(MatDestroy(&D[d]));
    PetscCall(MatDestroy(&DG[d]));
    PetscCall(VecDestroy(&g0[d]));
  }
  PetscCall(VecDestroy(&t));
  PetscCall(VecDestroy(&scale));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode PpeSolver::study_blend_rows(const particles::ParticleStore &ps, const neighbors::NeighborList &nl, Real c, BlendRegion region,
                                           decomp::Halo &halo)
{
  PetscFunctionBeginUser;
  // the surface rows: a free-surface fluid particle among the neighbours (within r_d), where the
  // stencils are one-sided and the density term's sum is cut off
  m_blend.assign(m_n_local, 0.0);
  std::vector<std::uint8_t> blended(ps.size(), 0);
  for (std::size_t i = 0; i < ps.n_owned; ++i) {
    if (ps.row[i] < 0 || !is_fluid(ps, i)) continue;
    bool near_surface = false;
    for (std::size_t k = nl.begin(i); k < nl.end(i) && !near_surface; ++k) near_surface = is_fluid(ps, nl[k]) && ps.free_surface[nl[k]];
    const bool in = c != 0 && (region == BlendRegion::all || (region == BlendRegion::surface) == near_surface);
    m_blend[ps.row[i] - m_row_begin] = in ? c : 0.0;
    blended[i] = in;
  }
  // a blended row on another rank reads this rank's gradients through the halo: the ghosts' flags
  // come from their owners, and the neighbour lists are symmetric within r_d
  PetscCall(halo.update(blended));
  m_dg_needed.assign(ps.size(), 0);
  for (std::size_t i = 0; i < ps.n_owned; ++i) {
    if (!is_fluid(ps, i)) continue;
    bool needed = blended[i];
    for (std::size_t k = nl.begin(i); k < nl.end(i) && !needed; ++k) needed = blended[nl[k]];
    m_dg_needed[i] = needed;
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode PpeSolver::blend_exact_projection(const particles::ParticleStore &ps, const neighbors::NeighborList &nl, const wls::Stencils &st,
                                                 const std::vector<std::uint8_t> &active, const boundary::WallState &walls,
                                                 const std::vector<Real> &source, Real rho0, Real gx, Real gy, Real c, bool pc_operator,
                                                 decomp::Halo &halo, BlendRegion region)
{
  PetscFunctionBeginUser;
  PetscCheck(region == BlendRegion::all || !pc_operator, m_comm, PETSC_ERR_SUP, "the assembled blend acts on every fluid row");
  PetscCall(assemble_operator()); // the blend is made from the Laplacian's entries
  PetscCall(PetscLogEventBegin(events::ppe_assemble, 0, 0, 0, 0));
  PetscCall(study_blend_rows(ps, nl, c, region, halo));
  m_op_pmat = pc_operator ? PETSC_TRUE : PETSC_FALSE;
  if (m_op) PetscCall(MatDestroy(&m_op)); // assemble() lets it go too; a second blend must not leak it
  m_shell = {&ps, &nl, &st, &active, &walls, &halo, rho0, gx, gy, c};
  study_virtual_share(ps, nl, st, active, walls, gx, gy);
  std::vector<Real> dg0; // D applied to the gradient of the dummies' hydrostatic offsets
  if (pc_operator) {
    PetscCall(study_assembled_blend(ps, nl, st, active, walls, rho0, gx, gy, c, halo, dg0));
  } else {
    PetscInt n_global;
    PetscCall(MatGetSize(m_A, &n_global, nullptr));
    PetscCall(MatCreateShell(m_comm, m_n_local, m_n_local, n_global, n_global, this, &m_op));
    PetscCall(MatShellSetOperation(m_op, MATOP_MULT, (void (*)(void))study_blend_mult));
    m_sp.assign(ps.size(), 0.0);
    PetscCall(study_apply_dg(m_sp, true, dg0));
  }
  // the system is stored negated (A = -L / rho, b = -s + the dummies' constants): on the right,
  // the fluid rows take (1 - c) of theirs plus c (-s' + D g0 / rho), s' the source without the
  // virtual predictor's share
  PetscScalar *b;
  PetscCall(VecGetArray(m_b, &b));
  for (std::size_t i = 0; i < ps.n_owned; ++i) {
    if (ps.row[i] < 0 || !is_fluid(ps, i)) continue;
    const PetscInt r = ps.row[i] - m_row_begin;
    const Real cr = m_blend[r];
    b[r] = (1 - cr) * b[r] + cr * (-(source[i] - m_virtual[i]) + dg0[r] / rho0);
  }
  PetscCall(VecRestoreArray(m_b, &b));
  PetscCall(PetscLogEventEnd(events::ppe_assemble, 0, 0, 0, 0));
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace cpm::ppe

/// \file exact_projection.cpp
/// \brief Study instrument: the PPE's fluid rows blended towards the exact projection, L -> D G.
///
/// The CPM Laplacian L is not the product of the CPM divergence D and gradient G, so the
/// corrected velocity keeps a divergence (L - D G) p / rho * dt, which the next step projects
/// again (docs/validation.md section 5). Here the product itself is formed, with PETSc's
/// MatMatMult (its rows reach two stencils out, past the halo, and PETSc fetches the remote rows
/// of G), and blended in. Not the method: a per-step MatMatMult, for measurements only.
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
                                           const std::vector<std::uint8_t> &active, Real gx, Real gy, PetscInt n_fluid, PetscInt per_row, Mat D[2])
{
  PetscFunctionBeginUser;
  // the divergence at each fluid PPE row over the velocities the corrector changes (a solid's is
  // its body's); the centre's own velocity enters with minus the coefficients' sum. The source's
  // divergence saw the solids at the virtual predictor v_w + g dt (fix 1, a device of the
  // Laplacian PPE); the exact projection aims at the divergence with the solids at v_w, so that
  // share, the sum over solid neighbours of gx_ij gx + gy_ij gy, is kept to be taken off.
  for (int d = 0; d < 2; ++d) PetscCall(create_aij(m_comm, m_n_local, n_fluid, per_row, &D[d]));
  m_virtual.assign(ps.n_owned, 0.0);
  for (std::size_t i = 0; i < ps.n_owned; ++i) {
    if (ps.row[i] < 0 || !is_fluid(ps, i)) continue;
    PetscScalar centre[2] = {0, 0};
    for (std::size_t q = nl.begin(i); q < nl.end(i); ++q) {
      if (!active[q]) continue;
      const std::size_t j = nl[q];
      const PetscScalar coef[2] = {st.gx[q], st.gy[q]};
      if (!is_fluid(ps, j)) m_virtual[i] += coef[0] * gx + coef[1] * gy;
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

PetscErrorCode PpeSolver::blend_exact_projection(const particles::ParticleStore &ps, const neighbors::NeighborList &nl, const wls::Stencils &st,
                                                 const std::vector<std::uint8_t> &active, const boundary::WallState &walls,
                                                 const std::vector<Real> &source, Real rho0, Real gx, Real gy, Real c, bool pc_operator,
                                                 decomp::Halo &halo)
{
  PetscFunctionBeginUser;
  PetscCall(PetscLogEventBegin(events::ppe_assemble, 0, 0, 0, 0));
  m_op_pmat = pc_operator ? PETSC_TRUE : PETSC_FALSE;
  PetscInt nf = 0;
  PetscCall(number_fluid(m_comm, ps, halo, m_fluid_col, &nf));
  std::size_t longest = 1;
  for (std::size_t i = 0; i < ps.n_owned; ++i) longest = std::max(longest, nl.end(i) - nl.begin(i) + 1);
  Mat G[2], D[2], DG[2];
  Vec g0[2], Dg0;
  PetscCall(study_gradient(ps, nl, st, walls, rho0, gx, gy, nf, (PetscInt)longest, G, g0));
  PetscCall(study_divergence(ps, nl, st, active, gx, gy, nf, (PetscInt)longest, D));
  for (int d = 0; d < 2; ++d) PetscCall(MatMatMult(D[d], G[d], MAT_INITIAL_MATRIX, PETSC_DEFAULT, &DG[d]));
  PetscCall(MatAXPY(DG[0], 1.0, DG[1], DIFFERENT_NONZERO_PATTERN));
  PetscCall(MatCreateVecs(m_A, nullptr, &Dg0));
  PetscCall(MatMult(D[0], g0[0], Dg0));
  PetscCall(MatMultAdd(D[1], g0[1], Dg0, Dg0));

  // the system is stored negated (A = -L / rho, b = -s + the dummies' constants): the fluid rows
  // become (1 - c) of themselves plus c (-(D G) / rho) and, on the right, c (-s' + D g0 / rho),
  // s' the source without the virtual predictor's share
  Vec scale;
  PetscScalar *sa, *b;
  const PetscScalar *ta;
  PetscCall(VecDuplicate(Dg0, &scale));
  PetscCall(VecGetArray(scale, &sa));
  PetscCall(VecGetArray(m_b, &b));
  PetscCall(VecGetArrayRead(Dg0, &ta));
  for (std::size_t i = 0; i < ps.n_owned; ++i) {
    if (ps.row[i] < 0) continue;
    const PetscInt r = ps.row[i] - m_row_begin;
    sa[r] = is_fluid(ps, i) ? 1 - c : 1;
    if (is_fluid(ps, i)) b[r] = (1 - c) * b[r] + c * (-(source[i] - m_virtual[i]) + ta[r] / rho0);
  }
  PetscCall(VecRestoreArrayRead(Dg0, &ta));
  PetscCall(VecRestoreArray(m_b, &b));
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
  PetscCall(VecDestroy(&Dg0));
  PetscCall(VecDestroy(&scale));
  PetscCall(PetscLogEventEnd(events::ppe_assemble, 0, 0, 0, 0));
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace cpm::ppe

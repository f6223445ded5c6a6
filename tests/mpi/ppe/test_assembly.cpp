/// \file test_assembly.cpp
/// \brief Decomposition independence of the PPE: the same particle set assembled on one rank and
/// on all ranks gives the same row classification and the same matrix action, mapped back by
/// particle id; and the hydrostatic solve reproduces rho g (h - y).
#include <cpm/geometry/particle_generation.hpp>
#include <cpm/time/integrator.hpp>
#include <gtest/gtest.h>
#include <cmath>
#include <map>
#include <random>

using namespace cpm;

namespace {
casefile::CaseSpec tank_case()
{
  casefile::CaseSpec s;
  s.name = "ppe_test";
  s.resolution.l0 = 0.02;
  casefile::WallSpec w;
  w.name = "tank";
  w.points = {{0, 0.5}, {0, 0}, {1, 0}, {1, 0.5}};
  s.geometry.walls.push_back(w);
  casefile::FluidRegionSpec f;
  f.lo = {0, 0}, f.hi = {1, 0.3};
  s.geometry.fluid.push_back(f);
  return s;
}

/// Distribute the generated set (fluid jittered deterministically by id, then its positions
/// scaled by `spread` about the origin, the tank's corner) over comm.
PetscErrorCode make(MPI_Comm comm, time::Integrator &integ, const casefile::CaseSpec &spec, Real spread = 1.0)
{
  PetscMPIInt rank, size;
  PetscFunctionBeginUser;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  auto gen = geometry::generate(spec);
  std::vector<Real> xs, ws;
  for (auto &g : gen) xs.push_back(g.x), ws.push_back(1.0);
  decomp::SlabPartition slabs;
  slabs.set_balanced(size, xs, ws);
  for (std::size_t k = 0; k < gen.size(); ++k) {
    auto g = gen[k];
    if (g.kind == Kind::fluid) {
      std::mt19937 rng((unsigned)k);
      std::uniform_real_distribution<Real> U(-0.1, 0.1);
      g.x += U(rng) * spec.resolution.l0, g.y += U(rng) * spec.resolution.l0;
      g.x *= spread, g.y *= spread;
    }
    // refresh_geometry migrates what spreading moved out of its slab
    if (slabs.owner(g.x) == rank)
      integ.particles.push_back(particles::ParticleRecord{g.x, g.y, 0, 0, 0, g.nx, g.ny, (GlobalId)k, (GlobalId)g.link, 0, (std::int8_t)g.kind});
  }
  PetscCall(integ.setup(comm, spec, slabs));
  PetscCall(integ.refresh_geometry());
  PetscFunctionReturn(PETSC_SUCCESS);
}

/// (gid, value) pairs of every rank, as gid -> value on every rank
std::map<GlobalId, Real> gather_by_gid(MPI_Comm comm, const std::vector<double> &mine)
{
  PetscMPIInt size;
  MPI_Comm_size(comm, &size);
  int c = (int)mine.size();
  std::vector<int> counts(size), displ(size, 0);
  MPI_Allgather(&c, 1, MPI_INT, counts.data(), 1, MPI_INT, comm);
  for (int r = 1; r < size; ++r) displ[r] = displ[r - 1] + counts[r - 1];
  std::vector<double> all(displ[size - 1] + counts[size - 1]);
  MPI_Allgatherv(mine.data(), c, MPI_DOUBLE, all.data(), counts.data(), displ.data(), MPI_DOUBLE, comm);
  std::map<GlobalId, Real> out;
  for (std::size_t k = 0; k < all.size(); k += 2) out[(GlobalId)all[k]] = all[k + 1];
  return out;
}

/// Matrix action on f(gid) = sin(3 gid); returns gid -> (row?, result). With blend, the
/// operator is the study's (1 - c) L + c D G with c = -1 in the given region.
PetscErrorCode action(time::Integrator &integ, std::map<GlobalId, Real> &out, const ppe::PpeSolver::BlendRegion *blend = nullptr)
{
  PetscFunctionBeginUser;
  auto &ps = integ.particles;
  std::vector<Real> src(ps.n_owned), inv(ps.n_owned, 1e-3), f(ps.n_owned), y;
  for (std::size_t i = 0; i < ps.n_owned; ++i) src[i] = std::cos((Real)ps.gid[i]), f[i] = std::sin(3.0 * (Real)ps.gid[i]);
  auto &ppe = integ.ppe_solver();
  PetscCall(ppe.assemble(ps, integ.neighbor_list(), integ.stencils(), integ.walls(), src, inv, 1000.0, 0.0, -9.81));
  if (blend)
    PetscCall(ppe.blend_exact_projection(ps, integ.neighbor_list(), integ.stencils(), integ.active(), integ.walls(), src, 1000.0, 0.0, -9.81, -1.0, false,
                                         integ.halo(), *blend));
  PetscCall(ppe.apply(ps, f, y));
  std::vector<double> mine;
  for (std::size_t i = 0; i < ps.n_owned; ++i)
    if (ps.row[i] >= 0) mine.push_back((double)ps.gid[i]), mine.push_back(y[i]);
  out = gather_by_gid(integ.comm(), mine);
  PetscFunctionReturn(PETSC_SUCCESS);
}
} // namespace

TEST(Ppe, SameActionOnOneAndAllRanks)
{
  const auto spec = tank_case();
  std::map<GlobalId, Real> serial, parallel;
  {
    time::Integrator one;
    ASSERT_EQ(make(PETSC_COMM_SELF, one, spec), PETSC_SUCCESS);
    ASSERT_EQ(action(one, serial), PETSC_SUCCESS);
  }
  {
    time::Integrator all;
    ASSERT_EQ(make(PETSC_COMM_WORLD, all, spec), PETSC_SUCCESS);
    ASSERT_EQ(action(all, parallel), PETSC_SUCCESS);
  }
  ASSERT_EQ(serial.size(), parallel.size()) << "same unknowns";
  ASSERT_GT(serial.size(), 500u);
  Real scale = 0;
  for (auto &[g, v] : serial) scale = std::max(scale, std::fabs(v));
  for (auto &[g, v] : serial) {
    ASSERT_TRUE(parallel.count(g)) << "gid " << g;
    EXPECT_NEAR(parallel[g], v, 1e-12 * scale) << "gid " << g;
  }
}

TEST(Ppe, StencilProductIsTheAssembledMatrix)
{
  // The default operator multiplies through the stencils (a MatShell): every row, Laplacian,
  // wall-extrapolation or extrapolated-surface, must act as the assembled matrix's does, on
  // every rank count (its ghost values come through the halo, a dummy's from its wall).
  // Variants: the walls' extrapolation rows (the default), their Laplacian rows, and the
  // extrapolated surface rows.
  for (int variant = 0; variant < 3; ++variant) {
    auto spec = tank_case();
    if (variant == 2) spec.numerics.surface_distance_ratio = 0.5;
    time::Integrator integ;
    ASSERT_EQ(make(PETSC_COMM_WORLD, integ, spec), PETSC_SUCCESS);
    auto &ps = integ.particles;
    auto &ppe = integ.ppe_solver();
    std::vector<Real> src(ps.n_owned, 1.0), inv(ps.n_owned), f(ps.n_owned), shell, assembled;
    for (std::size_t i = 0; i < ps.n_owned; ++i) inv[i] = 1e-3 * (1 + 0.1 * std::cos((Real)ps.gid[i])), f[i] = std::sin(3.0 * (Real)ps.gid[i]);
    ASSERT_EQ(ppe.assemble(ps, integ.neighbor_list(), integ.stencils(), integ.walls(), src, inv, 1000.0, 0.0, -9.81, ppe::WallRowMode{variant != 1, integ.neighbor_list().radius()}),
              PETSC_SUCCESS);
    ASSERT_TRUE(ppe.reads_stencils()) << "the default operator is the stencils' product";
    ASSERT_EQ(ppe.apply(ps, f, shell), PETSC_SUCCESS);
    ASSERT_EQ(ppe.assemble_operator(), PETSC_SUCCESS);
    ASSERT_FALSE(ppe.reads_stencils());
    ASSERT_EQ(ppe.apply(ps, f, assembled), PETSC_SUCCESS);
    Real scale = 0, worst = 0;
    std::size_t rows = 0, walls = 0, surface = 0;
    for (std::size_t i = 0; i < ps.n_owned; ++i) {
      if (ps.row[i] < 0) continue;
      scale = std::max(scale, std::fabs(assembled[i]));
      worst = std::max(worst, std::fabs(shell[i] - assembled[i]));
      ++rows, walls += (Kind)ps.kind[i] == Kind::wall, surface += ps.free_surface[i] != 0;
    }
    MPI_Allreduce(MPI_IN_PLACE, &scale, 1, MPIU_REAL, MPI_MAX, PETSC_COMM_WORLD);
    MPI_Allreduce(MPI_IN_PLACE, &worst, 1, MPIU_REAL, MPI_MAX, PETSC_COMM_WORLD);
    PetscPrintf(PETSC_COMM_WORLD, "variant %d: largest difference %.2e of %.2e\n", variant, (double)worst, (double)scale);
    EXPECT_GT(rows, 100u);
    EXPECT_GT(walls, 10u) << "wall rows are in the system";
    if (variant == 2) EXPECT_GT(surface, 10u) << "the extrapolated surface rows are unknowns";
    EXPECT_LT(worst, 1e-12 * scale) << "variant " << variant;
  }
}

TEST(Ppe, SurfaceBlendIsTheWholeBlendOnItsRowsAtAnyRankCount)
{
  // The surface-only blend evaluates D G only where its rows read it (the rows and their
  // neighbours, across the slab cuts through the halo). Each row's action must then be the
  // whole blend's (a row within r_d of the surface) or the method's (any other), on one rank and
  // on all of them.
  using Region = ppe::PpeSolver::BlendRegion;
  const auto spec = tank_case();
  std::map<GlobalId, Real> plain[2], whole[2], surface[2];
  for (int r = 0; r < 2; ++r) {
    time::Integrator integ;
    ASSERT_EQ(make(r ? PETSC_COMM_WORLD : PETSC_COMM_SELF, integ, spec), PETSC_SUCCESS);
    const Region all = Region::all, near = Region::surface;
    ASSERT_EQ(action(integ, plain[r]), PETSC_SUCCESS);
    ASSERT_EQ(action(integ, whole[r], &all), PETSC_SUCCESS);
    ASSERT_EQ(action(integ, surface[r], &near), PETSC_SUCCESS);
  }
  Real scale = 0;
  for (auto &[g, v] : whole[0]) scale = std::max(scale, std::fabs(v));
  for (int r = 0; r < 2; ++r) {
    ASSERT_EQ(surface[r].size(), plain[0].size());
    std::size_t blended = 0, kept = 0;
    for (auto &[g, v] : surface[r]) {
      const bool is_whole = std::fabs(v - whole[r][g]) <= 1e-12 * scale, is_plain = std::fabs(v - plain[r][g]) <= 1e-12 * scale;
      EXPECT_TRUE(is_whole || is_plain) << "gid " << g << (r ? " on all ranks" : " on one rank");
      blended += is_whole && !is_plain, kept += is_plain && !is_whole;
      EXPECT_NEAR(v, surface[0][g], 1e-12 * scale) << "gid " << g;
    }
    // the surface band: the 3 particle rows under the free-surface row (which has no PPE row) of
    // the 15, over the whole width (141 rows)
    EXPECT_GT(blended, 120u);
    EXPECT_GT(kept, 400u);
  }
}

TEST(Ppe, HydrostaticSolveFromRest)
{
  // A resting tank jittered by +-0.1 l0: with the virtual wall predictor, one step's PPE gives
  // rho g (h - y). The divergence source isolates the PPE from the density term, which by design
  // reacts to the jitter itself.
  auto spec = tank_case();
  time::Integrator integ;
  casefile::CaseSpec s = spec;
  s.numerics.source = casefile::NumericsSpec::Source::divergence;
  ASSERT_EQ(make(PETSC_COMM_WORLD, integ, s), PETSC_SUCCESS);
  time::StepContext ctx;
  ctx.dt = 2e-3;
  ASSERT_EQ(integ.step(ctx), PETSC_SUCCESS);
  EXPECT_GT(ctx.ppe.reason, 0);
  auto &ps = integ.particles;
  // the free-surface level: the top fluid row (jittered +-0.1 l0 around y = 0.3)
  double err2 = 0, ref2 = 0;
  for (std::size_t i = 0; i < ps.n_owned; ++i) {
    if ((Kind)ps.kind[i] != Kind::fluid || ps.free_surface[i]) continue;
    const double ref = 1000 * 9.81 * (0.3 - ps.y[i]);
    err2 += (ps.p[i] - ref) * (ps.p[i] - ref), ref2 += ref * ref;
  }
  MPI_Allreduce(MPI_IN_PLACE, &err2, 1, MPI_DOUBLE, MPI_SUM, PETSC_COMM_WORLD);
  MPI_Allreduce(MPI_IN_PLACE, &ref2, 1, MPI_DOUBLE, MPI_SUM, PETSC_COMM_WORLD);
  const double rel = std::sqrt(err2 / ref2);
  PetscPrintf(PETSC_COMM_WORLD, "hydrostatic first-step pressure error (jittered +-0.1 l0): %.3e\n", rel);
  EXPECT_LT(rel, 0.01);
}

namespace {
/// Row sums and stored entries of the matrix the preconditioner is built from, after one assembly
/// of the jittered tank with -ppe_pc_drop_tol set to `tol` (nullptr: the code's default).
PetscErrorCode pmat_of(const casefile::CaseSpec &spec, const char *tol, std::vector<Real> &row_sums, PetscLogDouble *nz, PetscLogDouble *nz_whole)
{
  PetscFunctionBeginUser;
  if (tol) PetscCall(PetscOptionsSetValue(nullptr, "-ppe_pc_drop_tol", tol));
  time::Integrator integ;
  PetscCall(make(PETSC_COMM_WORLD, integ, spec));
  auto &ps = integ.particles;
  std::vector<Real> src(ps.n_owned, 1.0), inv(ps.n_owned, 1e-3);
  auto &ppe = integ.ppe_solver();
  PetscCall(ppe.assemble(ps, integ.neighbor_list(), integ.stencils(), integ.walls(), src, inv, 1000.0, 0.0, -9.81));
  Mat P = ppe.preconditioning_matrix();
  Vec one, out;
  PetscCall(MatCreateVecs(P, &one, &out));
  PetscCall(VecSet(one, 1.0));
  PetscCall(MatMult(P, one, out));
  const PetscScalar *o;
  PetscInt n;
  PetscCall(VecGetLocalSize(out, &n));
  PetscCall(VecGetArrayRead(out, &o));
  row_sums.assign(o, o + n);
  PetscCall(VecRestoreArrayRead(out, &o));
  MatInfo info;
  PetscCall(MatGetInfo(P, MAT_GLOBAL_SUM, &info));
  *nz = info.nz_used;
  PetscCall(ppe.assemble_operator()); // the operator's entries (by default it is the stencils' product)
  PetscCall(MatGetInfo(ppe.matrix(), MAT_GLOBAL_SUM, &info));
  *nz_whole = info.nz_used;
  PetscCall(VecDestroy(&one));
  PetscCall(VecDestroy(&out));
  if (tol) PetscCall(PetscOptionsClearValue(nullptr, "-ppe_pc_drop_tol"));
  PetscFunctionReturn(PETSC_SUCCESS);
}
} // namespace

TEST(Ppe, SparsifiedPreconditioningMatrixKeepsTheRowSums)
{
  // the AMG is set up on the PPE matrix less its weak couplings, lumped into the diagonal: the
  // row sums (the matrix acting on a constant) must be the whole matrix's, with far fewer
  // entries; and that is the default (0.3), not an opt-in
  const auto spec = tank_case();
  std::vector<Real> whole, sparse;
  PetscLogDouble nz0, nz0_whole, nz, nz_whole;
  ASSERT_EQ(pmat_of(spec, "0", whole, &nz0, &nz0_whole), PETSC_SUCCESS);
  ASSERT_EQ(pmat_of(spec, nullptr, sparse, &nz, &nz_whole), PETSC_SUCCESS);
  EXPECT_EQ(nz_whole, nz0_whole) << "the PPE matrix does not depend on the drop tolerance";
  PetscPrintf(PETSC_COMM_WORLD, "entries: whole %.0f, sparsified by default %.0f (%.2f)\n", nz_whole, nz, nz / nz_whole);
  EXPECT_LT(nz, 0.5 * nz_whole);
  EXPECT_GT(nz, 0.2 * nz_whole) << "the nearest neighbours stay";
  ASSERT_EQ(whole.size(), sparse.size());
  Real scale = 0;
  for (Real v : whole) scale = std::max(scale, std::fabs(v));
  for (std::size_t r = 0; r < whole.size(); ++r) EXPECT_NEAR(sparse[r], whole[r], 1e-12 * std::max(scale, 1.0)) << "row " << r;
}

namespace {
/// One step of the tank (fluid spread by `spread`): gid -> (2 free surface + has a PPE row) of
/// the fluid, gid -> pressure of every PPE unknown, gathered on every rank; and the step's count
/// of particles made free surface by the sparse-density rule.
struct Stepped {
  std::map<GlobalId, int> flags;
  std::map<GlobalId, Real> pressure;
  PetscInt sparse = 0;
};
PetscErrorCode one_step(const casefile::CaseSpec &spec, Real spread, Real dt, Stepped &out)
{
  PetscFunctionBeginUser;
  time::Integrator integ;
  PetscCall(make(PETSC_COMM_WORLD, integ, spec, spread));
  time::StepContext ctx;
  ctx.dt = dt;
  PetscCall(integ.step(ctx));
  out.sparse = ctx.sparse_surface;
  const auto &ps = integ.particles;
  std::vector<double> flags, pressure;
  for (std::size_t i = 0; i < ps.n_owned; ++i) {
    if ((Kind)ps.kind[i] == Kind::fluid) flags.push_back((double)ps.gid[i]), flags.push_back(2 * ps.free_surface[i] + (ps.row[i] >= 0));
    if (ps.row[i] >= 0) pressure.push_back((double)ps.gid[i]), pressure.push_back(ps.p[i]);
  }
  for (auto &[g, f] : gather_by_gid(PETSC_COMM_WORLD, flags)) out.flags[g] = (int)f;
  out.pressure = gather_by_gid(PETSC_COMM_WORLD, pressure);
  PetscFunctionReturn(PETSC_SUCCESS);
}
} // namespace

TEST(Ppe, SparseCloudGetsNoRowsWaterKeepsThem)
{
  // numerics.sparse_surface_density: water at its lattice spacing (jittered) keeps every row the
  // arcs give it, next to walls and corners too, and so does a cloud spread to 1.1 l0 (number
  // density 0.78 n0 on a lattice); one spread to 1.25 l0 (0.54 n0), whose arcs still close, loses the rows
  // of its inside, and the step counts exactly those.
  auto on = tank_case();
  on.geometry.fluid[0].hi = {0.6, 0.2}; // room to spread
  auto off = on;
  off.numerics.sparse_surface_density = 0;
  ASSERT_GT(on.numerics.sparse_surface_density, 0.5) << "on by default";
  for (Real spread : {1.0, 1.1, 1.25}) {
    Stepped so, sn;
    ASSERT_EQ(one_step(off, spread, 1e-4, so), PETSC_SUCCESS);
    ASSERT_EQ(one_step(on, spread, 1e-4, sn), PETSC_SUCCESS);
    auto &a = so.flags, &b = sn.flags;
    const PetscInt nb = sn.sparse;
    ASSERT_EQ(a.size(), b.size());
    PetscInt interior_off = 0, flipped = 0, rows_on = 0;
    for (auto &[g, f] : a) {
      interior_off += (f & 2) == 0;
      rows_on += (b[g] & 1);
      if (b[g] != f) {
        ++flipped;
        EXPECT_EQ(f, 1) << "gid " << g << ": only interior particles with a row change";
        EXPECT_EQ(b[g], 2) << "gid " << g << ": and become free surface without one";
      }
    }
    PetscPrintf(PETSC_COMM_WORLD, "spread %.2f: %zu fluid, %d interior by the arcs, %d made free surface (counted %d), %d rows left\n", (double)spread, a.size(),
                (int)interior_off, (int)flipped, (int)nb, (int)rows_on);
    EXPECT_EQ(flipped, nb);
    if (spread < 1.2) {
      EXPECT_EQ(flipped, 0) << "water, and a cloud at 0.78 n0, keep their rows";
    } else {
      EXPECT_GT(interior_off, (PetscInt)(a.size() / 2)) << "the premise: the arcs alone leave most of the cloud interior";
      EXPECT_GT(flipped, (PetscInt)(interior_off * 3 / 4)) << "the cloud's inside loses its rows";
    }
  }
}

TEST(Ppe, SourceFromTheSparseRulesSumsIsTheSameBits)
{
  // With the rule on, the PPE source takes the rule's kernel sums and looks again only at the
  // truncation. A threshold that flips nothing (1e-9 n0) against the rule off must give the same
  // pressure bit for bit, for both density kernels (the MPS weight truncates within r_e only).
  for (auto kernel : {casefile::NumericsSpec::DensityKernel::wendland, casefile::NumericsSpec::DensityKernel::mps}) {
    auto off = tank_case();
    off.numerics.density_kernel = kernel;
    off.numerics.sparse_surface_density = 0;
    auto on = off;
    on.numerics.sparse_surface_density = 1e-9;
    Stepped so, sn;
    ASSERT_EQ(one_step(off, 1.0, 1e-3, so), PETSC_SUCCESS);
    ASSERT_EQ(one_step(on, 1.0, 1e-3, sn), PETSC_SUCCESS);
    auto &a = so.pressure, &b = sn.pressure;
    ASSERT_EQ(a.size(), b.size());
    ASSERT_GT(a.size(), 500u);
    std::size_t differ = 0;
    for (auto &[g, v] : a) differ += !(b.count(g) && b[g] == v);
    EXPECT_EQ(differ, 0u) << "kernel " << (int)kernel;
  }
}

TEST(Ppe, ExtrapolatedSurfaceRowsHoldWithTheDummiesHydrostaticValues)
{
  // numerics.surface_distance_ratio: each free-surface row is p_i + d n . grad p_i = 0 with a
  // dummy's pressure put in as its wall's plus rho g . (r_d - r_w). Gravity tilted sideways gives
  // the side walls' dummies, which the surface's corner rows reach, a nonzero offset, so the
  // solved pressure must satisfy the rows with the dummies' values as WallState sets them (a sign
  // error in the offset's share of the right-hand side fails here), on any rank count.
  auto spec = tank_case();
  spec.numerics.source = casefile::NumericsSpec::Source::divergence;
  spec.numerics.clamp_negative_pressure = false; // the row's own solution, not the clamp's
  spec.fluid.gravity = {-3.0, -9.81};
  spec.numerics.surface_distance_ratio = 0.5;
  time::Integrator integ;
  ASSERT_EQ(make(PETSC_COMM_WORLD, integ, spec), PETSC_SUCCESS);
  time::StepContext ctx;
  ctx.dt = 2e-3;
  ASSERT_EQ(integ.step(ctx), PETSC_SUCCESS);
  ASSERT_GT(ctx.ppe.reason, 0);
  const auto &ps = integ.particles;
  const auto &nl = integ.neighbor_list();
  const auto &st = integ.stencils();
  const auto &walls = integ.walls();
  const Real scale = 1000 * 9.81 * 0.3;
  long rows = 0, with_offset = 0;
  Real worst = 0;
  for (std::size_t i = 0; i < ps.n_owned; ++i) {
    if ((Kind)ps.kind[i] != Kind::fluid || !ps.free_surface[i] || ps.row[i] < 0) continue;
    Real d, nx, ny;
    integ.surface_row_geometry(i, &d, &nx, &ny);
    ASSERT_GT(d, 0);
    Real px, py;
    st.gradient(nl, ps.p, i, &px, &py);
    worst = std::max(worst, std::fabs(ps.p[i] + d * (nx * px + ny * py)));
    ++rows;
    bool offset = false;
    for (std::size_t k = nl.begin(i); k < nl.end(i); ++k) {
      const std::size_t j = nl[k];
      if ((Kind)ps.kind[j] != Kind::dummy || (st.gx[k] == 0 && st.gy[k] == 0)) continue;
      const std::ptrdiff_t w = walls.wall_of[j];
      offset |= w >= 0 && std::fabs(ps.x[j] - ps.x[w]) > 0.5 * spec.resolution.l0;
    }
    with_offset += offset;
  }
  long totals[2] = {rows, with_offset};
  MPI_Allreduce(MPI_IN_PLACE, totals, 2, MPI_LONG, MPI_SUM, PETSC_COMM_WORLD);
  MPI_Allreduce(MPI_IN_PLACE, &worst, 1, MPIU_REAL, MPI_MAX, PETSC_COMM_WORLD);
  PetscPrintf(PETSC_COMM_WORLD, "extrapolated surface rows: %ld, %ld reaching a side wall's dummies; largest |p + d n . grad p| %.3e Pa\n", totals[0], totals[1],
              (double)worst);
  EXPECT_GT(totals[0], 40);
  EXPECT_GT(totals[1], 0);
  EXPECT_LT(worst, 1e-6 * scale);
}

/// \file test_halo.cpp
/// \brief Migration conserves particles and ids; the halo holds exactly the particles within its
/// width of the slab edges, and update() refreshes ghosts with their owners' values. Any rank count.
#include <cpm/decomp/halo.hpp>
#include <gtest/gtest.h>
#include <algorithm>
#include <cmath>
#include <random>
#include <set>

using namespace cpm;

namespace {
Real value_of(GlobalId g) { return 1.5 + 0.001 * (Real)g; }
} // namespace

TEST(Halo, MigrateBuildUpdate)
{
  MPI_Comm comm = PETSC_COMM_WORLD;
  PetscMPIInt rank, size;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  // 400 x 20 lattice on [0, 4] x [0, 0.2]; each rank starts with a scrambled share
  const int nx = 400, ny = 20;
  const Real l0 = 0.01;
  particles::ParticleStore ps;
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> pick(0, size - 1);
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j) {
      const GlobalId g = (GlobalId)i * ny + j;
      if (pick(rng) != rank) continue;
      ps.push_back(particles::ParticleRecord{i * l0, j * l0, 0, 0, value_of(g), 0, 0, g, -1, 0, 0});
    }
  std::vector<Real> xs, ws;
  for (int i = 0; i < nx; ++i) xs.push_back(i * l0), ws.push_back(1.0);
  decomp::SlabPartition slabs;
  slabs.set_balanced(size, xs, ws);
  PetscInt moved;
  ASSERT_EQ(decomp::migrate(comm, slabs, ps, &moved), PETSC_SUCCESS);
  long long n = (long long)ps.n_owned, total = 0;
  MPI_Allreduce(&n, &total, 1, MPI_LONG_LONG, MPI_SUM, comm);
  EXPECT_EQ(total, (long long)nx * ny);
  for (std::size_t i = 0; i < ps.n_owned; ++i) {
    EXPECT_EQ(slabs.owner(ps.x[i]), rank);
    EXPECT_DOUBLE_EQ(ps.p[i], value_of(ps.gid[i])) << "record travelled intact";
  }
  // ids unique across ranks
  std::vector<long long> mine(ps.gid.begin(), ps.gid.begin() + ps.n_owned), all((std::size_t)total);
  std::vector<int> counts(size), displ(size, 0);
  int c = (int)mine.size();
  MPI_Allgather(&c, 1, MPI_INT, counts.data(), 1, MPI_INT, comm);
  for (int r = 1; r < size; ++r) displ[r] = displ[r - 1] + counts[r - 1];
  MPI_Allgatherv(mine.data(), c, MPI_LONG_LONG, all.data(), counts.data(), displ.data(), MPI_LONG_LONG, comm);
  EXPECT_EQ(std::set<long long>(all.begin(), all.end()).size(), (std::size_t)total);

  const Real width = 0.056;
  decomp::Halo halo;
  ASSERT_EQ(halo.build(comm, slabs, width, ps), PETSC_SUCCESS);
  // expected ghosts: every lattice particle owned by a neighbour slab within width of my edges
  std::size_t expect = 0;
  for (int i = 0; i < nx; ++i) {
    const Real x = i * l0;
    const int o = slabs.owner(x);
    if (o == rank - 1 && x >= slabs.lo(rank) - width) expect += ny;
    if (o == rank + 1 && x < slabs.hi(rank) + width) expect += ny;
  }
  EXPECT_EQ(ps.n_ghost, expect);
  for (std::size_t i = ps.n_owned; i < ps.size(); ++i) EXPECT_NE(slabs.owner(ps.x[i]), rank);
  // owners change their values; update() must carry them to the ghosts
  for (std::size_t i = 0; i < ps.n_owned; ++i) ps.p[i] = -value_of(ps.gid[i]), ps.row[i] = (PetscInt)ps.gid[i] + 7;
  for (std::size_t i = ps.n_owned; i < ps.size(); ++i) ps.p[i] = 0, ps.row[i] = -1;
  ASSERT_EQ(halo.update({&ps.p}), PETSC_SUCCESS);
  ASSERT_EQ(halo.update(ps.row), PETSC_SUCCESS);
  for (std::size_t i = ps.n_owned; i < ps.size(); ++i) {
    EXPECT_DOUBLE_EQ(ps.p[i], -value_of(ps.gid[i]));
    EXPECT_EQ(ps.row[i], (PetscInt)ps.gid[i] + 7);
  }
}

TEST(Halo, SlabTooThinFailsCollectively)
{
  MPI_Comm comm = PETSC_COMM_WORLD;
  PetscMPIInt size;
  MPI_Comm_size(comm, &size);
  decomp::SlabPartition slabs;
  std::vector<Real> xs, ws;
  for (int i = 0; i < 100; ++i) xs.push_back(i * 0.001), ws.push_back(1);
  slabs.set_balanced(size, xs, ws);
  PetscPushErrorHandler(PetscReturnErrorHandler, nullptr);
  PetscErrorCode ierr = slabs.check_width(comm, 0.2, 0.0, 0.1);
  PetscPopErrorHandler();
  if (size == 1) EXPECT_EQ(ierr, PETSC_SUCCESS) << "one slab spans everything";
  else EXPECT_NE(ierr, PETSC_SUCCESS) << "every rank reports the error";
}

/// \file test_velocity_jumps.cpp
/// \brief The velocity-jump monitor counts exactly the fluid particles over its limit, over all
/// ranks, and describes each stage's largest jump once, on the rank that owns it. Any rank count.
#include <cpm/time/velocity_jumps.hpp>
#include <gtest/gtest.h>
#include <algorithm>
#include <string>
#include <vector>

using namespace cpm;

namespace {
// 50 particles per rank moving at 1 m/s; ids rank * 100 + k; every fifth one a wall particle
particles::ParticleStore make_store(int rank)
{
  particles::ParticleStore ps;
  for (int k = 0; k < 50; ++k)
    ps.push_back(particles::ParticleRecord{0.01 * k, 0.1 * rank, 1.0, 0.0, 0, 0, 0, (GlobalId)(rank * 100 + k), -1, 0, (std::int8_t)(k % 5 == 0 ? Kind::wall : Kind::fluid)});
  return ps;
}
struct Described {
  std::vector<std::size_t> who;
  std::function<std::string(std::size_t)> fn()
  {
    return [this](std::size_t i) {
      who.push_back(i);
      return std::string("test particle");
    };
  }
};
} // namespace

// one rank's store and a monitor at the default ratio 3
class VelocityJumpsTest : public ::testing::Test {
protected:
  void SetUp() override
  {
    MPI_Comm_rank(comm, &rank);
    MPI_Comm_size(comm, &size);
    ps = make_store(rank);
    jumps.configure(3.0);
  }
  MPI_Comm comm = PETSC_COMM_WORLD;
  PetscMPIInt rank = 0, size = 1;
  particles::ParticleStore ps;
  time::VelocityJumps jumps;
};

TEST_F(VelocityJumpsTest, CountsOverLimitAndNamesTheLargestOnce)
{
  jumps.begin_step(1.0, 10 * 9.81 * 1e-4); // limit max(3 x 1 m/s, 10 g dt) = 3 m/s
  jumps.mark(ps);
  ps.u[1] += 2.9;                        // under the limit
  ps.v[2] += 3.1;                        // over
  ps.u[3] -= 2.5, ps.v[3] += 2.5;        // |dv| 3.54: over, the largest on this rank unless the last rank
  ps.u[5] += 50.0;                       // a wall particle: not counted
  if (rank == size - 1) ps.v[7] -= 4.0 + rank; // the global largest
  jumps.check_since_mark(time::Stage::shifting, ps);
  Described d;
  PetscInt count = -1;
  ASSERT_EQ(jumps.report(comm, 12, 0.5, d.fn(), &count), PETSC_SUCCESS);
  EXPECT_EQ(count, 2 * size + 1);
  if (rank == size - 1) {
    ASSERT_EQ(d.who.size(), 1u);
    EXPECT_EQ(d.who[0], 7u);
  } else {
    EXPECT_TRUE(d.who.empty());
  }
}

TEST_F(VelocityJumpsTest, QuietAtRestAndWhenOff)
{
  std::vector<Real> u0 = ps.u, v0 = ps.v;
  // with a fastest speed of 0 (a tank at rest) the floor 10 g dt decides: 0.049 m/s at dt = 5e-4
  jumps.begin_step(0.0, 10 * 9.81 * 5e-4);
  for (std::size_t i = 0; i < ps.n_owned; ++i) ps.v[i] -= 9.81 * 5e-4; // gravity for one step
  jumps.check(time::Stage::viscous, ps, u0, v0, ps.u, ps.v);
  ps.u[1] += 0.05;
  jumps.check(time::Stage::pressure, ps, u0, v0, ps.u, ps.v);
  Described d;
  PetscInt count = -1;
  ASSERT_EQ(jumps.report(comm, 1, 5e-4, d.fn(), &count), PETSC_SUCCESS);
  EXPECT_EQ(count, size); // only the 0.05 m/s kick on each rank
  // every rank's largest is the same: one rank (the lowest) describes it
  EXPECT_EQ(d.who.size(), rank == 0 ? 1u : 0u);
  ASSERT_EQ(jumps.report(comm, 1, 5e-4, d.fn(), &count), PETSC_SUCCESS);
  EXPECT_EQ(count, 0) << "a step is reported once";
  time::VelocityJumps off;
  off.configure(0.0);
  off.begin_step(1.0, 0.0);
  off.check(time::Stage::pressure, ps, u0, v0, ps.u, ps.v);
  ASSERT_EQ(off.report(comm, 1, 5e-4, d.fn(), &count), PETSC_SUCCESS);
  EXPECT_EQ(count, 0);
}

TEST_F(VelocityJumpsTest, RanksWithoutJumpsAndStagesOnDifferentRanks)
{
  jumps.begin_step(1.0, 0.0);
  jumps.mark(ps);
  if (rank == size - 1) ps.u[4] += 5.0, ps.u[6] += 3.5; // collisions: only on the last rank
  jumps.check_since_mark(time::Stage::collision, ps);
  jumps.mark(ps);
  if (rank == 0) ps.v[8] += 4.0; // shifting: only on rank 0
  jumps.check_since_mark(time::Stage::shifting, ps);
  Described d;
  PetscInt count = -1;
  ASSERT_EQ(jumps.report(comm, 3, 0.1, d.fn(), &count), PETSC_SUCCESS);
  EXPECT_EQ(count, 3);
  std::vector<std::size_t> expect;
  if (rank == 0) expect.push_back(8);
  if (rank == size - 1) expect.push_back(4);
  std::sort(d.who.begin(), d.who.end()), std::sort(expect.begin(), expect.end());
  EXPECT_EQ(d.who, expect);
}

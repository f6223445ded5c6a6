// read_memory: the kernel's figures are read, consistent with each other, and they see memory
// the process touches (anonymous) apart from what it shares.
#include <cpm/core/memory.hpp>
#include <gtest/gtest.h>
#include <cstring>
#if defined(__GLIBC__)
#include <malloc.h>
#endif
#include <vector>

TEST(Memory, ReadingIsConsistent)
{
  const cpm::MemoryReading m = cpm::read_memory();
  ASSERT_TRUE(m.ok) << "Linux provides /proc/self/status and smaps_rollup";
  EXPECT_GT(m.rss, 0);
  EXPECT_GE(m.hwm, m.rss);
  EXPECT_LE(m.pss, m.rss + 4096);
  EXPECT_GT(m.pss_anon, 0);
  EXPECT_LE(m.pss_anon, m.pss);
  EXPECT_LE(cpm::proportional_peak(m), m.hwm);
  EXPECT_GE(cpm::proportional_peak(m), m.pss);
}

TEST(Memory, TouchedHeapIsCountedAsAnonymous)
{
  const cpm::MemoryReading before = cpm::read_memory();
  const std::size_t bytes = 64u << 20;
  std::vector<char> block(bytes);
  std::memset(block.data(), 1, bytes); // resident only once written
  const cpm::MemoryReading after = cpm::read_memory();
  ASSERT_TRUE(before.ok && after.ok);
  volatile char keep = block[bytes / 2];
  (void)keep;
  EXPECT_GT(after.pss_anon - before.pss_anon, 0.95 * bytes);
  EXPECT_LT(after.pss_anon - before.pss_anon, 1.10 * bytes);
  EXPECT_GT(after.hwm - before.hwm, 0.90 * bytes); // a new peak: the run's start held less
  EXPECT_GT(cpm::proportional_peak(after) - cpm::proportional_peak(before), 0.90 * bytes);
}

// What SuperLU_DIST's constructor does when Debian's PETSc loads it (this test binary does not
// load PETSc, so it is done here): no mapped blocks, no trimming, and a freed block stays
// resident. After set_large_block_threshold it goes back to the kernel.
namespace {
double resident_after_freeing(std::size_t bytes, double *held)
{
  {
    std::vector<char> block(bytes);
    std::memset(block.data(), 1, bytes);
    volatile char keep = block[bytes / 2];
    (void)keep;
    *held = cpm::read_memory().rss;
  }
  return cpm::read_memory().rss;
}
} // namespace

TEST(Memory, LargeFreedBlocksLeaveTheResidentSet)
{
#if !defined(__GLIBC__)
  GTEST_SKIP() << "mallopt is glibc's";
#else
  const std::size_t bytes = 32u << 20;
  double held = 0;
  ASSERT_EQ(mallopt(M_MMAP_MAX, 0), 1);
  ASSERT_EQ(mallopt(M_TRIM_THRESHOLD, -1), 1);
  double after = resident_after_freeing(bytes, &held);
  EXPECT_LT(held - after, 0.1 * bytes) << "as SuperLU_DIST leaves glibc, the freed block stays";
  cpm::set_large_block_threshold(1u << 20);
  after = resident_after_freeing(bytes, &held);
  EXPECT_GT(held - after, 0.9 * bytes);
#endif
}

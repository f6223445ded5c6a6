// read_memory: the kernel's figures are read, consistent with each other, and they see memory
// the process touches (anonymous) apart from what it shares.
#include <cpm/core/memory.hpp>
#include <gtest/gtest.h>
#include <cstring>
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

/// \file memory.cpp
/// \brief read_memory: /proc/self/status (VmHWM, VmRSS) and /proc/self/smaps_rollup (Pss);
/// set_large_block_threshold: mallopt.
#include <cpm/core/memory.hpp>
#include <cstdio>
#include <cstring>
#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace cpm {

namespace {
/// The "Key: N kB" fields named in keys[] from a /proc file; returns how many were found.
int read_kb_fields(const char *path, const char *const keys[], double *values, int n) noexcept
{
  std::FILE *f = std::fopen(path, "r");
  if (!f) return 0;
  char line[256];
  int found = 0;
  while (std::fgets(line, sizeof line, f))
    for (int k = 0; k < n; ++k) {
      const std::size_t len = std::strlen(keys[k]);
      double kb;
      if (std::strncmp(line, keys[k], len) == 0 && std::sscanf(line + len, " %lf", &kb) == 1) values[k] = kb * 1024.0, ++found;
    }
  std::fclose(f);
  return found;
}
} // namespace

MemoryReading read_memory() noexcept
{
  MemoryReading m;
  const char *const status_keys[] = {"VmHWM:", "VmRSS:"};
  const char *const rollup_keys[] = {"Pss:", "Pss_Anon:"};
  double status[2] = {0, 0}, rollup[2] = {0, 0};
  if (read_kb_fields("/proc/self/status", status_keys, status, 2) != 2) return m;
  if (read_kb_fields("/proc/self/smaps_rollup", rollup_keys, rollup, 2) != 2) return m;
  m.ok = true, m.hwm = status[0], m.rss = status[1], m.pss = rollup[0], m.pss_anon = rollup[1];
  return m;
}

void set_large_block_threshold(unsigned long bytes) noexcept
{
#if defined(__GLIBC__)
  // SuperLU_DIST (which Debian's PETSc links) sets M_MMAP_MAX = 0 and M_TRIM_THRESHOLD = -1 in
  // a constructor when it is loaded: no block is ever mapped on its own, and the heap is never
  // trimmed, so nothing freed is returned. glibc's defaults back (65536 maps, a 128 KiB trim
  // threshold), with a fixed mapping threshold.
  (void)mallopt(M_MMAP_MAX, 65536);
  (void)mallopt(M_TRIM_THRESHOLD, 128 * 1024);
  (void)mallopt(M_MMAP_THRESHOLD, (int)bytes);
#else
  (void)bytes;
#endif
}

} // namespace cpm

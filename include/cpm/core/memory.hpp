/// \file memory.hpp
/// \brief This process's memory, as the kernel counts it (Linux /proc/self/status and smaps_rollup).
///
/// The peak resident set (VmHWM) counts every page the process has mapped, including the shared
/// libraries' pages, which every rank of a node maps from one copy in the page cache: summed over
/// ranks it counts PETSc's, hypre's and MPI's code once per rank. The proportional set size (Pss)
/// divides each shared page among the processes that map it, so its sum over a job's ranks is
/// what the job holds. Not collective.
#pragma once

namespace cpm {

struct MemoryReading {
  bool ok = false;    ///< false where /proc does not provide the figures (then all are 0)
  double hwm = 0;     ///< peak resident set, bytes
  double rss = 0;     ///< resident set now
  double pss = 0;     ///< proportional set now: shared pages divided among their sharers
  double pss_anon = 0; ///< of it, anonymous memory (the heap, the stacks: the process's own data)
};

/// The reading now (about a millisecond for a few hundred MB: the kernel walks the page tables).
MemoryReading read_memory() noexcept;

/// The peak with the shared pages counted proportionally: hwm - (rss - pss). The shared pages
/// are the same at the peak as now (the libraries are mapped for the whole run), so this is the
/// peak resident set less the over-count of what other processes also map.
inline double proportional_peak(const MemoryReading &m) noexcept { return m.hwm - (m.rss - m.pss); }

/// Makes every heap block of at least `bytes` a mapping of its own, returned to the kernel when
/// freed, and lets glibc trim the heap again (-cpm_memory_lean; nothing off glibc). As loaded,
/// nothing freed is ever returned: SuperLU_DIST, which Debian's PETSc links, sets M_MMAP_MAX = 0
/// and M_TRIM_THRESHOLD = -1 in a constructor, so every block comes from the heap and a freed
/// one stays resident until a later block fits in it. The resident peak then holds at once what
/// the phases of a step hold in turn (the stencils' Laplacian, freed after the PPE assembly, and
/// the preconditioner, made after it). Returned pages are faulted in again when they are reused.
void set_large_block_threshold(unsigned long bytes) noexcept;

} // namespace cpm

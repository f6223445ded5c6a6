/// \file buffers.hpp
/// \brief Capacity policy for the per-step buffers (stencil coefficients, neighbour rows, PPE arrays).
#pragma once
#include <cstddef>
#include <vector>

namespace cpm {

/// \brief Room for n elements in a buffer whose contents are about to be rewritten from scratch.
///
/// A std::vector grown by resize or push_back doubles its capacity and holds the old and the new
/// storage at once while it copies; for the stencil and matrix arrays (tens of bytes per
/// particle each) that transient set the run's peak memory. Here the old storage is released
/// before the new is taken, and the new one has 1/16 headroom, so that the slow growth of a
/// run's neighbour count reallocates rarely. Contents are not kept.
template <class T> void reserve_fresh(std::vector<T> &v, std::size_t n)
{
  if (v.capacity() >= n) return;
  std::vector<T>().swap(v);
  v.reserve(n + n / 16);
}

/// \brief Gives a per-step buffer's storage back once the step no longer reads it (clear() keeps
/// the capacity). The heap never shrinks in this process (SuperLU_DIST turns glibc's trimming
/// off, src/core/memory.cpp), so what matters is that the blocks of a later phase can reuse it:
/// a buffer held from one step's phase to the next step's counts in the PPE solve's peak.
template <class T> void release(std::vector<T> &v) { std::vector<T>().swap(v); }

} // namespace cpm

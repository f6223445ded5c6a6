/// \file types.hpp
/// \brief Basic scalar, index and id types shared by every module.
#pragma once
#include <petscsys.h>
#include <cmath>
#include <cstdint>
#include <petscversion.h>

// PETSc 3.19 introduced PETSC_SUCCESS; on 3.18 success is plain 0.
#if PETSC_VERSION_LT(3, 19, 0) && !defined(PETSC_SUCCESS)
  #define PETSC_SUCCESS 0
#endif

namespace cpm {
using Real = PetscReal;
using Index = PetscInt;
using GlobalId = std::int64_t; ///< persistent particle id, assigned once, never reused

/// Particle kinds. Wall particles carry pressure unknowns; dummies get theirs from a wall particle.
enum class Kind : std::int8_t { fluid = 0, wall = 1, dummy = 2 };
inline constexpr const char *kind_names[] = {"fluid", "wall", "dummy"};

/// Distance between particles. std::hypot guards against overflow and underflow that
/// flume-scale offsets never reach, and costs several times more in the neighbour loops.
inline Real dist(Real dx, Real dy) noexcept { return std::sqrt(dx * dx + dy * dy); }
} // namespace cpm

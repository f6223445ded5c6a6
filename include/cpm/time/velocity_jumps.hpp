/// \file velocity_jumps.hpp
/// \brief Names the stage of a step that changed a fluid particle's velocity implausibly.
///
/// A spray event (a few particles shot off at several times the flow's speed) shows in a run only
/// as a collapsing dt and, later, particles removed at the domain's edge. This monitor compares
/// each fluid particle's velocity before and after every stage that changes it (viscous
/// predictor, pressure correction, collision, shifting, wall push) and counts a jump when one
/// stage changes it by more than `ratio` times the fastest fluid speed at the start of the step
/// (and by more than 10 g dt, so a tank starting from rest is quiet). Per stage, the largest
/// jump of the step is reported with its particle. It only observes: no state changes, so a run
/// with it on is bitwise the run with it off. A count is of particle-stages: one particle can
/// jump in several stages of a step. The penetration check's reflection is not watched: like the
/// wall push it only removes normal speed, at most the particle's own, so with a ratio >= 1 it
/// can only follow a jump already counted upstream.
#pragma once
#include <cpm/core/types.hpp>
#include <cpm/particles/particle_store.hpp>
#include <array>
#include <functional>
#include <string>
#include <vector>

namespace cpm::time {

enum class Stage : int { viscous, pressure, collision, shifting, wall_push };
constexpr int n_stages = 5;
const char *stage_name(Stage s);

class VelocityJumps {
public:
  /// ratio <= 0 turns the monitor off.
  void configure(Real ratio) { m_ratio = ratio; }
  bool enabled() const { return m_ratio > 0; }
  Real ratio() const { return m_ratio; }
  /// Start a step: v_max is the global fastest fluid speed at its start; changes up to floor
  /// (10 g dt in the integrator) are never jumps.
  void begin_step(Real v_max, Real floor);
  /// Remember the owned particles' current velocities (the "before" of the next check).
  void mark(const particles::ParticleStore &ps);
  /// Compare the owned fluid particles' current velocities with the last mark.
  void check_since_mark(Stage s, const particles::ParticleStore &ps);
  /// Compare two given velocity fields over the owned fluid particles.
  void check(Stage s, const particles::ParticleStore &ps, const std::vector<Real> &u0, const std::vector<Real> &v0, const std::vector<Real> &u1,
             const std::vector<Real> &v1);
  /// Collective: sum this step's jumps over ranks; if any, the rank holding each stage's largest
  /// prints it with describe(i) for its particle (ties: the lowest rank). Returns the step's
  /// global count in *count, then forgets them, so a second call for the step reports nothing.
  PetscErrorCode report(MPI_Comm comm, PetscInt step, Real t, const std::function<std::string(std::size_t)> &describe, PetscInt *count);

private:
  struct Worst {
    Real dv = 0;
    std::size_t i = 0;
    PetscInt n = 0;
  };
  Real m_ratio = 0, m_limit = 0, m_vmax = 0, m_floor = 0;
  std::array<Worst, n_stages> m_worst{};
  std::vector<Real> m_u, m_v;
};

} // namespace cpm::time

/// \file simulation.hpp
/// \brief The application skeleton: setup (case, options, particles, solver), run (time loop,
/// probes, monitor, output) and finalize (summary). main() brackets it with PetscInitialize and
/// PetscFinalize, so every PETSc object dies before PetscFinalize.
///
/// Options Database Keys:
///   -case FILE.yaml           the case (required)
///   -out DIR                  output directory (overrides output.dir)
///   -set key.path=value       override any case key; repeatable
///   -cpm_max_steps N          stop after N steps (testing)
///   -cpm_monitor <bool>       one-line progress monitor (default true)
/// Collective on PETSC_COMM_WORLD.
#pragma once
#include <cpm/case/case_spec.hpp>
#include <cpm/geometry/particle_generation.hpp>
#include <cpm/io/snapshot_writer.hpp>
#include <cpm/probes/probe_set.hpp>
#include <cpm/time/integrator.hpp>
#include <cpm/wave/solitary.hpp>
#include <cstdio>
#include <string>
#include <vector>

namespace cpm::app {

class Simulation {
public:
  /// \brief Parse the command line and the case, create output and the initial state.
  /// On invalid input, prints every problem to stderr and sets *input_ok = false (no output written).
  PetscErrorCode setup(int argc, char **argv, bool *input_ok);
  PetscErrorCode run();
  /// \brief Exit status for main: 0 completed, 2 failed numerically.
  int exit_status() const { return m_status == "completed" ? 0 : 2; }
  /// Overrides applied after the command line's -set (the calibration's trial runs), and a
  /// suffix for the output directory. Call before setup().
  void add_overrides(const std::vector<std::string> &ov, const std::string &out_suffix)
  {
    m_extra_overrides = ov, m_out_suffix = out_suffix;
  }
  const casefile::CaseSpec &spec() const { return m_spec; }
  /// \brief Parse the command line and the case only (no output, no particles). Collective.
  PetscErrorCode read_only(int argc, char **argv, bool *input_ok)
  {
    PetscFunctionBeginUser;
    PetscCallMPI(MPI_Comm_rank(m_comm, &m_rank));
    PetscCallMPI(MPI_Comm_size(m_comm, &m_size));
    PetscCall(read_case(argc, argv, input_ok));
    PetscFunctionReturn(PETSC_SUCCESS);
  }
  /// Peak of a timeseries column seen so far (0 if there is no such column).
  Real probe_max(const std::string &column) const;
  /// JSON object recorded under summary.json wave.calibration.
  void set_calibration_note(const std::string &json) { m_calibration_note = json; }

private:
  PetscErrorCode read_case(int argc, char **argv, bool *input_ok);
  PetscErrorCode create_particles();
  Real initial_pressure(const geometry::GeneratedParticle &g) const;
  PetscErrorCode sample_and_write(bool force_snapshot);
  PetscErrorCode monitor(double wall_start);
  PetscErrorCode write_summary(double wall_s);
  /// Rank 0 only; false if the file could not be written.
  bool write_summary_file(double wall_s, const std::string &phases, double ppe_solve_time, double rss_sum, const long long n_now[3]);

  MPI_Comm m_comm = PETSC_COMM_WORLD;
  PetscMPIInt m_rank = 0, m_size = 1;
  casefile::CaseSpec m_spec;
  std::string m_resolved_yaml, m_out;
  time::Integrator m_integ;
  time::StepContext m_ctx;
  probes::ProbeSet m_probes;
  io::SnapshotWriter m_snapshots;
  FILE *m_csv = nullptr;
  PetscInt m_max_steps = -1;
  PetscBool m_monitor = PETSC_TRUE;
  Real m_next_snapshot = 0, m_next_sample = 0;
  long long m_counts[3] = {0, 0, 0}; ///< fluid, wall, dummy at t = 0
  long long m_particle_steps = 0;
  long long m_wall_pushes_total = 0;
  long long m_ppe_its_total = 0, m_ppe_its_max = 0, m_ppe_rows_total = 0;
  long long m_fallback_first = 0, m_fallback_none = 0, m_fallback_surface = 0, m_dry_contact = 0;
  std::string m_status = "running", m_failure;
  wave::SolitaryWave m_wave;
  Real m_time_origin = 0;          ///< t at which the theoretical crest passes wave.time_origin_x
  std::string m_calibration_note;  ///< JSON object describing the calibration, if one ran
  std::vector<std::string> m_extra_overrides;
  std::string m_out_suffix;
};

} // namespace cpm::app

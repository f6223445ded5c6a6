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
///   -restart FILE.h5          continue the run saved in a checkpoint (its own case; -set may
///                             change keys such as time.end); output goes to -out or the
///                             checkpoint's directory
///   -cpm_test_kill_in_checkpoint N  testing: SIGKILL inside the N-th checkpoint write
///   -cpm_test_nan_at_step N   testing: a NaN pressure at step N (the fault path)
///
/// Checkpoints (OUT/checkpoint.h5) are written every output.checkpoint_interval simulated
/// seconds, every output.checkpoint_wall_interval wall seconds, at the end of the run, and on
/// SIGTERM, SIGINT or SIGUSR1 (then the run stops with status "interrupted"). When a step fails,
/// the state at its start goes to OUT/checkpoint_before_failure.h5 and checkpoint.h5 is kept.
/// Collective on PETSC_COMM_WORLD.
#pragma once
#include <cpm/case/case_spec.hpp>
#include <cpm/geometry/particle_generation.hpp>
#include <cpm/io/checkpoint.hpp>
#include <cpm/io/run_file.hpp>
#include <cpm/io/snapshot_writer.hpp>
#include <cpm/probes/probe_set.hpp>
#include <cpm/time/integrator.hpp>
#include <cpm/wave/solitary.hpp>
#include <cstdio>
#include <string>
#include <vector>

namespace cpm::app {

/// Process-wide: SIGTERM, SIGINT and SIGUSR1 ask the running simulation to checkpoint and stop at
/// the end of the current step (clusters send SIGTERM before the time limit). Call after
/// PetscInitialize, whose own handler would abort instead.
void install_signal_handlers();

class Simulation {
public:
  Simulation() = default;
  Simulation(const Simulation &) = delete;
  Simulation &operator=(const Simulation &) = delete;
  ~Simulation();
  /// \brief Parse the command line and the case, create output and the initial state.
  /// On invalid input, prints every problem to stderr and sets *input_ok = false (no output written).
  PetscErrorCode setup(int argc, char **argv, bool *input_ok);
  PetscErrorCode run();
  /// \brief Exit status for main: 0 completed, 2 failed numerically, 4 interrupted by a signal
  /// (after its checkpoint).
  int exit_status() const { return m_status == "completed" ? 0 : m_status == "interrupted" ? 4 : 2; }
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
  /// Negative PPE solutions since the start (Integrator::clamp_negative_pressure): particle-steps
  /// of fluid and of wall rows, and the most negative value with its time.
  struct NegativePressure {
    long long fluid = 0, wall = 0;
    Real most = 0, most_t = 0;
  };
  PetscErrorCode read_case(int argc, char **argv, bool *input_ok);
  /// the -cpm_study_ options' misuse with this case, or nullptr
  const char *study_option_error() const;
  PetscErrorCode create_particles();
  PetscErrorCode lock_output(bool *locked);
  PetscErrorCode restore_particles();
  PetscErrorCode restore_run_state();
  PetscErrorCode pack_fill();
  PetscErrorCode open_timeseries();
  /// The run's state for a checkpoint: the given step context and line counters (this rank's),
  /// the probes' memory and the application counters. Collective.
  PetscErrorCode make_state(const time::StepContext &ctx, const std::vector<long long> &lines_local, io::RunState *st);
  /// ctx's negative-pressure counters summed over the ranks, the most negative value with its time. Collective.
  PetscErrorCode negative_pressure_totals(const time::StepContext &ctx, NegativePressure *out) const;
  PetscErrorCode checkpoint(const std::string &file, const particles::ParticleStore &ps, const time::StepContext &ctx, const std::vector<long long> &lines_local);
  std::string provenance_json() const;
  Real initial_pressure(const geometry::GeneratedParticle &g) const;
  PetscErrorCode sample_and_write(bool force_snapshot);
  PetscErrorCode monitor(double wall_start);
  PetscErrorCode write_summary(double wall_s);
  /// Rank 0 only; false if the file could not be written.
  /// summary.json's "memory" (sums over the ranks: peak RSS, the peak with shared pages counted
  /// proportionally, Pss and its anonymous part at the end)
  std::string memory_json(const double sums[4]) const;
  std::string m_memory_json = "null";
  bool write_summary_file(double wall_s, const std::string &phases, const std::string &comm, double ppe_solve_time, double rss_sum, const long long n_now[3]);

  MPI_Comm m_comm = PETSC_COMM_WORLD;
  PetscMPIInt m_rank = 0, m_size = 1;
  casefile::CaseSpec m_spec;
  std::string m_resolved_yaml, m_out;
  time::Integrator m_integ;
  time::StepContext m_ctx;
  probes::ProbeSet m_probes;
  io::SnapshotWriter m_snapshots;
  FILE *m_csv = nullptr;
  io::RunFile m_runfile;    ///< rank 0: run.h5
  std::vector<double> m_row;
  PetscInt m_max_steps = -1;
  PetscBool m_monitor = PETSC_TRUE;
  Real m_next_snapshot = 0, m_next_sample = 0;
  long long m_counts[3] = {0, 0, 0}; ///< fluid, wall, dummy at t = 0
  long long m_particle_steps = 0, m_segment_particle_steps = 0; ///< all segments / this one (throughput)
  long long m_wall_pushes_total = 0;
  long long m_collisions_total[2] = {0, 0}; ///< fluid pairs, fluid-solid contacts (numerics.collision), summed over ranks
  NegativePressure m_negative; ///< over all ranks, as of the last summary
  long long m_ppe_its_total = 0, m_ppe_its_max = 0, m_ppe_rows_total = 0;
  long long m_ppe_resized = 0, m_ppe_reused = 0, m_ppe_fallbacks = 0, m_ppe_pmat_fallbacks = 0, m_ppe_stencil_steps = 0;
  long long m_migrated = 0; ///< particles moved between ranks in this segment (communication volume) ///< steps whose PPE changed size on some rank (no preconditioner reuse possible)
  double m_imbalance_sum = 0, m_imbalance_max = 1, m_work_imbalance_sum = 0, m_work_imbalance_max = 1; ///< over the steps, at the balance checks' values
  long long m_fallback_first = 0, m_fallback_none = 0, m_fallback_surface = 0, m_dry_contact = 0, m_sparse_surface = 0, m_surface_row_fallbacks = 0;
  std::string m_status = "running", m_failure;
  wave::SolitaryWave m_wave;
  Real m_time_origin = 0;          ///< t at which the theoretical crest passes wave.time_origin_x
  std::string m_calibration_note;  ///< JSON object describing the calibration, if one ran
  time::PackingReport m_packing;   ///< what numerics.packing did (a fresh run only)
  bool m_packed = false;
  std::vector<std::string> m_extra_overrides;
  std::string m_out_suffix;
  // restart and checkpoints
  std::string m_restart_path, m_restart_dir;
  io::RunState m_restart;
  int m_restart_ranks = 0;
  long long m_segment = 0;           ///< 0: a fresh run; k: the k-th continuation
  long long m_csv_rows = 0;          ///< data rows in timeseries.csv
  Real m_next_checkpoint = 0;
  double m_wall_before = 0;          ///< wall time of the segments before this one
  double m_last_checkpoint_wall = 0, m_run_start = 0;
  Real m_t_segment_start = 0; ///< t at the start of this segment (0, or the checkpoint's)
  PetscInt m_step_segment_start = 0; ///< step at the start of this segment
  PetscInt m_kill_in_checkpoint = -1, m_nan_step = -1;
  PetscReal m_jump_ratio = 3; ///< the velocity-jump monitor (time/velocity_jumps.hpp)
  PetscBool m_jump_ratio_set = PETSC_FALSE;
  PetscBool m_push_log = PETSC_FALSE; ///< -cpm_push_log
  PetscInt m_study_projections = 1;                  ///< -cpm_study_projections (Integrator::set_study)
  PetscInt m_study_divergence_per_second = 0; ///< -cpm_study_divergence_per_second: off, everywhere, interior
  PetscReal m_study_exact_projection = 0;     ///< -cpm_study_exact_projection: the fraction of D G in the fluid rows
  PetscBool m_study_exact_pc_operator = PETSC_FALSE; ///< -cpm_study_exact_projection_pc_operator
  PetscInt m_study_exact_region = 0;                 ///< -cpm_study_exact_projection_region: all, surface, interior
  const char *m_removed_option = nullptr; ///< a study option since made a case key: an error naming the key
  PetscReal m_study_position_weight = 0.5;           ///< -cpm_study_position_weight (Integrator::set_position_weight)
  int m_checkpoints = 0;
  particles::ParticleStore m_good;   ///< owned particles at the start of the current step
  time::StepContext m_good_ctx;
  std::vector<long long> m_good_lines;
  std::string m_started, m_ended, m_command_line;
  int m_lock_fd = -1; ///< rank 0: flock on OUT/.cpm_lock
};

} // namespace cpm::app

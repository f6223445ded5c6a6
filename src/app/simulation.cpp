/// \file simulation.cpp
/// \brief Case reading and broadcast, particle creation and distribution, the time loop, outputs.
#include <cpm/app/simulation.hpp>
#include <cpm/case/case_loader.hpp>
#include <cpm/case/flume_geometry.hpp>
#include <cpm/core/error.hpp>
#include <cpm/core/events.hpp>
#include <cpm/core/memory.hpp>
#include <cpm/core/version.hpp>
#include <cpm/geometry/particle_generation.hpp>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <csignal>
#include <ctime>
#include <hdf5.h>
#include <fcntl.h>
#include <sys/file.h>
#include <sys/resource.h>
#include <unistd.h>
#include <hypre/HYPRE_config.h>

namespace cpm::app {

namespace {
volatile std::sig_atomic_t g_signal = 0, g_in_time_loop = 0;
extern "C" void on_stop_signal(int sig)
{
  // Before the time loop there is nothing to checkpoint: stop at once, as without the handler
  // (a long setup, such as generating particles, would otherwise ignore the signal).
  if (!g_in_time_loop) {
    std::signal(sig, SIG_DFL);
    std::raise(sig);
    return;
  }
  g_signal = sig;
}

std::string utc_now()
{
  char buf[32];
  const std::time_t now = std::time(nullptr);
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  return buf;
}

std::string json_escape(const std::string &s)
{
  std::string o;
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\', o += c;
    else if (c == '\n') o += "\\n";
    else if ((unsigned char)c < 0x20) o += ' ';
    else o += c;
  }
  return o;
}
std::string num(double v)
{
  if (!std::isfinite(v)) return "null";
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}
} // namespace

void install_signal_handlers()
{
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  for (int sig : {SIGTERM, SIGINT, SIGUSR1}) sigaction(sig, &sa, nullptr);
}

const char *Simulation::study_option_error() const
{
  using Source = casefile::NumericsSpec::Source;
  const Source src = m_spec.numerics.source;
  const bool relax = m_study_divergence_per_second != 0;
  if (!(m_study_exact_projection >= -1 && m_study_exact_projection <= 1)) return "-cpm_study_exact_projection must be in [-1, 1] (the fraction of D G in the PPE's fluid rows)";
  if (!(m_study_position_weight >= 0 && m_study_position_weight <= 1)) return "-cpm_study_position_weight must be in [0, 1] (the weight of the corrected velocity in the position update)";
  if (m_removed_option) return m_removed_option;
  if (m_spec.numerics.surface_distance_ratio > 0 && (m_study_exact_projection != 0 || m_study_projections > 1))
    return "numerics.surface_distance_ratio > 0 is not combined with -cpm_study_exact_projection or -cpm_study_projections (their rows assume p = 0 at the surface)";
  if (m_study_projections < 1) return "-cpm_study_projections must be >= 1 (projections per step)";
  if (m_study_projections > 1 && m_spec.wave.type == casefile::WaveSpec::Type::paddle)
    return "-cpm_study_projections > 1 is for fixed walls (a moving body's acceleration belongs to the first projection's boundary data)";
  if (m_study_exact_region != 0 && m_study_exact_projection == 0) return "-cpm_study_exact_projection_region needs -cpm_study_exact_projection c != 0";
  if (m_study_exact_region != 0 && m_study_exact_pc_operator) return "-cpm_study_exact_projection_region is for the matrix-free blend (not with _pc_operator)";
  if (m_study_exact_pc_operator && m_study_exact_projection == 0) return "-cpm_study_exact_projection_pc_operator needs -cpm_study_exact_projection c != 0";
  if (relax && !(m_spec.numerics.regularisation_dt > 0)) return "-cpm_study_divergence_per_second needs numerics.regularisation_dt > 0";
  if ((m_study_projections > 1 || relax || m_study_exact_projection != 0) && src == Source::density)
    return "the -cpm_study_ options need a divergence in the PPE source (numerics.source: mixed or divergence, not density)";
  if (m_study_divergence_per_second == 2 && src == Source::divergence)
    return "-cpm_study_divergence_per_second interior needs the density term (numerics.source: mixed): it acts where that term's sum is whole";
  return nullptr;
}

PetscErrorCode Simulation::read_case(int argc, char **argv, bool *input_ok)
{
  char case_path[PETSC_MAX_PATH_LEN] = "", out_dir[PETSC_MAX_PATH_LEN] = "";
  PetscBool has_case = PETSC_FALSE, has_out = PETSC_FALSE;
  char restart[PETSC_MAX_PATH_LEN] = "";
  PetscBool has_restart = PETSC_FALSE;
  PetscFunctionBeginUser;
  PetscOptionsBegin(m_comm, nullptr, "cpm-petsc application options", "CPM");
  PetscCall(PetscOptionsString("-case", "case file (YAML)", "Simulation::setup", case_path, case_path, sizeof case_path, &has_case));
  PetscCall(PetscOptionsString("-out", "output directory (overrides output.dir)", "Simulation::setup", out_dir, out_dir, sizeof out_dir, &has_out));
  char last_set[PETSC_MAX_PATH_LEN] = "";
  PetscCall(PetscOptionsString("-set", "override a case key: -set key.path=value (repeatable)", "Simulation::setup", last_set, last_set, sizeof last_set, nullptr));
  PetscCall(PetscOptionsInt("-cpm_max_steps", "stop after this many steps", "Simulation::run", m_max_steps, &m_max_steps, nullptr));
  PetscCall(PetscOptionsBool("-cpm_monitor", "one-line progress monitor", "Simulation::run", m_monitor, &m_monitor, nullptr));
  PetscCall(PetscOptionsString("-restart", "continue from this checkpoint (OUT/checkpoint.h5)", "Simulation::setup", restart, restart, sizeof restart, &has_restart));
  PetscCall(PetscOptionsReal("-cpm_jump_ratio", "report fluid velocity changes within one stage of a step above this many times the fastest fluid speed (0: off)",
                             "Simulation::run", m_jump_ratio, &m_jump_ratio, &m_jump_ratio_set));
  PetscCall(PetscOptionsBool("-cpm_push_log", "print every wall push (a fluid particle put back to l0/2 from a wall line) as a PUSH line",
                             "Integrator::keep_off_walls", m_push_log, &m_push_log, nullptr));
  PetscBool lean = PETSC_FALSE;
  PetscCall(PetscOptionsBool("-cpm_memory_lean",
                             "return every freed block of 1 MiB or more to the kernel: a lower resident peak (the phases of a step share the "
                             "memory), paid in page faults every step",
                             "Simulation::setup", lean, &lean, nullptr));
  // before the case's arrays exist, so that every large block is served this way
  if (lean) set_large_block_threshold(1ul << 20);
  PetscCall(PetscOptionsInt("-cpm_study_projections", "study: projections per step, the corrected velocity projected again N - 1 times (1: the method)",
                            "Integrator::project_again", m_study_projections, &m_study_projections, nullptr));
  const char *const relax_modes[] = {"off", "everywhere", "interior"};
  PetscCall(PetscOptionsEList("-cpm_study_divergence_per_second",
                              "study: the divergence u^n carries in projected at the rate 1 / numerics.regularisation_dt, not fully every step, at every PPE row or "
                              "only where the density term acts",
                              "Integrator::pressure_source", relax_modes, 3, relax_modes[m_study_divergence_per_second], &m_study_divergence_per_second, nullptr));
  PetscCall(PetscOptionsReal("-cpm_study_exact_projection",
                             "study: the PPE's fluid rows (1 - c) L + c D G, the CPM Laplacian blended towards the product of the divergence and the gradient "
                             "(1: the corrected velocity meets the source's divergence exactly; 0: the method)",
                             "PpeSolver::blend_exact_projection", m_study_exact_projection, &m_study_exact_projection, nullptr));
  PetscCall(PetscOptionsBool("-cpm_study_exact_projection_pc_operator",
                             "study: build the PPE preconditioner from the blended operator, not from L (with -ppe_pc_type lu: D G is near-singular)",
                             "PpeSolver::blend_exact_projection", m_study_exact_pc_operator, &m_study_exact_pc_operator, nullptr));
  const char *const regions[] = {"all", "surface", "interior"};
  PetscCall(PetscOptionsEList("-cpm_study_exact_projection_region",
                              "study: the fluid rows the blend acts on: all, those with a free-surface fluid neighbour (within r_d of the surface), or the others",
                              "PpeSolver::blend_exact_projection", regions, 3, regions[m_study_exact_region], &m_study_exact_region, nullptr));
  PetscCall(PetscOptionsReal("-cpm_study_position_weight",
                             "study: r^{k+1} = r^k + ((1 - b) v^k + b v^{k+1}) dt, the weight b of the corrected velocity in the position update (0.5: the method's "
                             "trapezoid)",
                             "Integrator::step", m_study_position_weight, &m_study_position_weight, nullptr));
  PetscBool removed = PETSC_FALSE;
  PetscCall(PetscOptionsHasName(nullptr, nullptr, "-cpm_study_surface_extrapolation", &removed));
  m_removed_option = removed ? "-cpm_study_surface_extrapolation D is now the case key numerics.surface_distance_ratio: use -set numerics.surface_distance_ratio=D" : nullptr;
  PetscCall(PetscOptionsInt("-cpm_test_nan_at_step", "testing: a NaN pressure at this step", "Simulation::run", m_nan_step, &m_nan_step, nullptr));
  PetscCall(PetscOptionsInt("-cpm_test_kill_in_checkpoint", "testing: SIGKILL inside the N-th checkpoint write", "Simulation::run", m_kill_in_checkpoint,
                            &m_kill_in_checkpoint, nullptr));
  PetscOptionsEnd();
  *input_ok = false;
  for (int a = 0; a < argc; ++a) m_command_line += (a ? " " : "") + std::string(argv[a]);
  if (has_restart && has_case) {
    PetscCall(PetscFPrintf(m_comm, PETSC_STDERR, "cpm_petsc: error: -restart continues the checkpoint's own case; drop -case (change keys such as time.end with -set)\n"));
    PetscFunctionReturn(PETSC_SUCCESS);
  }
  std::string text, error;
  if (has_restart) {
    m_restart_path = restart;
    PetscCall(io::read_checkpoint_state(m_comm, m_restart_path, &m_restart, &m_restart_ranks));
    text = m_restart.strings["case_yaml"];
    std::snprintf(case_path, sizeof case_path, "%s", (m_restart_path + " (its case)").c_str());
    const auto slash = m_restart_path.find_last_of('/');
    m_restart_dir = slash == std::string::npos ? "." : m_restart_path.substr(0, slash);
  } else if (!has_case) {
    PetscBool help;
    PetscCall(PetscOptionsHasHelp(nullptr, &help));
    if (!help) PetscCall(PetscFPrintf(m_comm, PETSC_STDERR, "cpm_petsc: no case given; usage: mpirun -n N cpm_petsc -case FILE.yaml [-out DIR] [-set key.path=value ...] [PETSc options]\n"));
    PetscFunctionReturn(PETSC_SUCCESS);
  }
  // -set may be repeated; the options database keeps only the last one, so read argv directly
  std::vector<std::string> overrides;
  for (int a = 1; a + 1 < argc; ++a)
    if (std::string(argv[a]) == "-set") overrides.emplace_back(argv[++a]);
  overrides.insert(overrides.end(), m_extra_overrides.begin(), m_extra_overrides.end());

  // rank 0 reads the file; every rank parses the same text
  int ok = 1;
  if (m_rank == 0 && !has_restart) ok = casefile::read_case_file(case_path, &text, &error) ? 1 : 0;
  PetscCallMPI(MPI_Bcast(&ok, 1, MPI_INT, 0, m_comm));
  if (!ok) {
    PetscCall(PetscFPrintf(m_comm, PETSC_STDERR, "cpm_petsc: error: %s\n", error.c_str()));
    PetscFunctionReturn(PETSC_SUCCESS);
  }
  long long len = (long long)text.size();
  PetscCallMPI(MPI_Bcast(&len, 1, MPI_LONG_LONG, 0, m_comm));
  text.resize((std::size_t)len);
  PetscCallMPI(MPI_Bcast(text.data(), (int)len, MPI_CHAR, 0, m_comm));
  auto result = casefile::load_case_text(text, case_path, overrides);
  if (!result.ok) {
    for (const auto &e : result.errors) PetscCall(PetscFPrintf(m_comm, PETSC_STDERR, "cpm_petsc: error: %s\n", e.c_str()));
    PetscCall(PetscFPrintf(m_comm, PETSC_STDERR, "cpm_petsc: %d error(s) in the case; nothing was run\n", (int)result.errors.size()));
    PetscFunctionReturn(PETSC_SUCCESS);
  }
  m_spec = result.spec;
  if (has_restart) {
    m_spec.source_file = m_restart.strings["case_file"];
    if (!has_out) m_spec.output.dir = m_restart_dir;
  }
  if (has_out) m_spec.output.dir = out_dir;
  if (!m_out_suffix.empty()) m_spec.output.dir += m_out_suffix;
  m_resolved_yaml = casefile::to_yaml(m_spec);
  m_out = m_spec.output.dir;
  if (m_spec.wave.calibration.enabled) {
    bool found = false;
    for (const auto &p : m_spec.probes) found |= p.name == m_spec.wave.calibration.gauge && p.type == casefile::ProbeSpec::Type::gauge;
    if (!found) {
      PetscCall(PetscFPrintf(m_comm, PETSC_STDERR, "cpm_petsc: error: %s: wave.calibration.gauge: '%s' is not a gauge probe of this case; nothing was run\n",
                             m_spec.source_file.c_str(), m_spec.wave.calibration.gauge.c_str()));
      PetscFunctionReturn(PETSC_SUCCESS);
    }
  }
  const char *study_error = study_option_error();
  if (study_error) {
    PetscCall(PetscFPrintf(m_comm, PETSC_STDERR, "cpm_petsc: error: %s; nothing was run\n", study_error));
    PetscFunctionReturn(PETSC_SUCCESS);
  }
  // the case's petsc: block sits below the command line and PETSC_OPTIONS: set only what is unset
  for (const auto &[key, value] : m_spec.petsc_options) {
    PetscBool set;
    PetscCall(PetscOptionsHasName(nullptr, nullptr, key.c_str(), &set));
    if (!set) PetscCall(PetscOptionsSetValue(nullptr, key.c_str(), value.empty() ? nullptr : value.c_str()));
  }
  *input_ok = true;
  PetscFunctionReturn(PETSC_SUCCESS);
}

Real Simulation::initial_pressure(const geometry::GeneratedParticle &g) const
{
  // a flume starts from its still-water (or placed-wave) hydrostatic state, so probes at t = 0
  // read p(0) and the first solve starts warm; other cases start from p = 0
  const auto &fl = m_spec.flume;
  if (!fl.enabled || fl.profile.empty() || g.kind == Kind::dummy) return 0.0;
  const Real xs = casefile::shoreline_x(fl.profile, fl.depth, fl.profile.front()[0]);
  if (g.x >= xs) return 0.0;
  Real level = fl.depth;
  if (m_spec.wave.type == casefile::WaveSpec::Type::solitary) {
    // hydrostatic below the column's top particle, the row the fill kept
    const wave::SolitaryWave w(m_spec.wave.height, fl.depth - fl.profile.front()[1], std::fabs(m_spec.fluid.gravity[1]));
    const Real l0 = m_spec.resolution.l0;
    level += casefile::direct_fill_rise(w.eta(g.x, m_spec.wave.crest_x), l0);
  }
  return m_spec.fluid.density * std::fabs(m_spec.fluid.gravity[1]) * std::max(level - g.y, Real(0));
}

PetscErrorCode Simulation::create_particles()
{
  PetscFunctionBeginUser;
  const auto gen = geometry::generate(m_spec);
  std::vector<Real> xs(gen.size()), ws(gen.size());
  for (std::size_t k = 0; k < gen.size(); ++k) {
    xs[k] = gen[k].x;
    ws[k] = decomp::cost_weight(gen[k].kind);
    ++m_counts[(int)gen[k].kind];
  }
  decomp::SlabPartition slabs;
  slabs.set_balanced(m_size, xs, ws);
  auto &ps = m_integ.particles;
  for (std::size_t k = 0; k < gen.size(); ++k) {
    if (slabs.owner(gen[k].x) != m_rank) continue;
    const auto &g = gen[k];
    ps.push_back(particles::ParticleRecord{g.x, g.y, g.u, g.v, initial_pressure(g), g.nx, g.ny, (GlobalId)k, (GlobalId)g.link, g.body, (std::int8_t)g.kind});
  }
  PetscCheck(m_counts[0] > 0, m_comm, PETSC_ERR_USER_INPUT, "%s: geometry.fluid: the fluid regions contain no particles at l0 = %g (check the regions against the walls)",
             m_spec.source_file.c_str(), (double)m_spec.resolution.l0);
  PetscCall(m_integ.setup(m_comm, m_spec, slabs));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::setup(int argc, char **argv, bool *input_ok)
{
  PetscFunctionBeginUser;
  PetscCallMPI(MPI_Comm_rank(m_comm, &m_rank));
  PetscCallMPI(MPI_Comm_size(m_comm, &m_size));
  PetscCall(events::register_all());
  PetscCall(read_case(argc, argv, input_ok));
  if (!*input_ok) PetscFunctionReturn(PETSC_SUCCESS);
  PetscCall(PetscLogStagePush(events::stage_setup));
  m_started = utc_now();
  {
    // refused like bad input: one line, exit 1, nothing written
    bool locked = false;
    PetscCall(lock_output(&locked));
    if (!locked) {
      *input_ok = false;
      PetscCall(PetscLogStagePop());
      PetscFunctionReturn(PETSC_SUCCESS);
    }
  }
  if (m_rank == 0) {
    std::error_code ec;
    std::filesystem::create_directories(m_out + "/snapshots", ec);
    std::ofstream(m_out + "/resolved_case.yaml") << m_resolved_yaml;
  }
  PetscCallMPI(MPI_Barrier(m_comm));
  m_integ.inject_nan_at_step(m_nan_step);
  m_integ.set_jump_ratio(m_jump_ratio);
  m_integ.set_push_log(m_push_log);
  m_integ.set_study(m_study_projections, (time::Integrator::DivergenceRelax)m_study_divergence_per_second, m_study_exact_projection, m_study_exact_pc_operator);
  m_integ.set_position_weight(m_study_position_weight);
  m_integ.set_blend_region((ppe::PpeSolver::BlendRegion)m_study_exact_region);
  m_integ.set_track_density(std::find(m_spec.output.fields.begin(), m_spec.output.fields.end(), "density") != m_spec.output.fields.end());
  if (m_restart_path.empty()) PetscCall(create_particles());
  else PetscCall(restore_particles());
  m_probes.setup(m_spec, m_integ);
  if (m_spec.wave.type != casefile::WaveSpec::Type::none) {
    const Real z0 = m_spec.flume.profile.front()[1];
    m_wave = wave::SolitaryWave(m_spec.wave.height, m_spec.flume.depth - z0, std::fabs(m_spec.fluid.gravity[1]));
    if (m_spec.wave.has_time_origin)
      m_time_origin = m_integ.paddle() ? m_integ.paddle()->crest_time(m_spec.wave.time_origin_x) : (m_spec.wave.time_origin_x - m_spec.wave.crest_x) / m_wave.c();
  }
  m_snapshots.setup(m_out, m_spec.output.fields, m_spec.output.compression,
                    {{"case", m_spec.name}, {"version", version_string}, {"git_sha", git_sha}, {"ranks", std::to_string(m_size)}});
  m_ctx.dt = m_spec.time.dt;
  m_next_checkpoint = m_spec.output.checkpoint_interval;
  // a continued run starts from the saved state exactly: no geometry refresh (it would reorder
  // the particles and the continuation would no longer equal the uninterrupted run)
  if (m_restart_path.empty()) {
    PetscCall(m_integ.refresh_geometry());
    if (m_spec.numerics.packing.iterations > 0) PetscCall(pack_fill());
  } else PetscCall(restore_run_state());
  PetscCall(PetscLogStagePop());
  PetscCall(open_timeseries());
  m_last_checkpoint_wall = MPI_Wtime();
  PetscCall(PetscPrintf(m_comm, "cpm-petsc %s (%s): case %s on %d rank(s): %lld fluid, %lld wall, %lld dummy particles, l0 = %g, output in %s\n", version_string,
                        git_sha, m_spec.name.c_str(), m_size, m_counts[0], m_counts[1], m_counts[2], (double)m_spec.resolution.l0, m_out.c_str()));
  if (!m_restart_path.empty())
    PetscCall(PetscPrintf(m_comm, "continuing from %s (written by %d rank(s)) at step %" PetscInt_FMT ", t = %g\n", m_restart_path.c_str(), m_restart_ranks, m_ctx.step,
                          (double)m_ctx.t));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::lock_output(bool *locked)
{
  PetscFunctionBeginUser;
  // Two runs writing one directory would corrupt each other's files; so would the ranks of a run
  // whose mpirun was killed and which keep going as orphans. Rank 0 holds an exclusive lock on
  // OUT/.cpm_lock for the run's lifetime (released by the kernel however the process ends).
  std::string why;
  if (m_rank == 0) {
    std::error_code ec;
    std::filesystem::create_directories(m_out, ec);
    const std::string path = m_out + "/.cpm_lock";
    m_lock_fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (m_lock_fd < 0) {
      why = "cannot create " + path;
    } else if (::flock(m_lock_fd, LOCK_EX | LOCK_NB) != 0) {
      char buf[64] = "";
      const ssize_t n = ::pread(m_lock_fd, buf, sizeof buf - 1, 0);
      why = "output directory " + m_out + " is in use by another run (pid " + std::string(buf, n > 0 ? (std::size_t)n : 0) +
            ", from " + path + "); wait for it to end or use another -out";
      ::close(m_lock_fd), m_lock_fd = -1;
    } else {
      const std::string pid = std::to_string(::getpid());
      if (::ftruncate(m_lock_fd, 0) != 0 || ::pwrite(m_lock_fd, pid.data(), pid.size(), 0) < 0) why = "cannot write " + path;
    }
  }
  int bad = why.empty() ? 0 : 1;
  PetscCallMPI(MPI_Bcast(&bad, 1, MPI_INT, 0, m_comm));
  if (bad) PetscCall(PetscFPrintf(m_comm, PETSC_STDERR, "cpm_petsc: error: %s; nothing was run\n", why.c_str()));
  *locked = !bad;
  PetscFunctionReturn(PETSC_SUCCESS);
}

Simulation::~Simulation()
{
  if (m_lock_fd >= 0) ::close(m_lock_fd);
}

PetscErrorCode Simulation::restore_particles()
{
  PetscFunctionBeginUser;
  // the same rank count continues with each rank's own particles, in order, and the same cuts
  // (bitwise continuation); another rank count re-cuts the slabs from all particles
  const bool same = m_restart_ranks == m_size;
  std::vector<particles::ParticleRecord> recs;
  PetscCall(io::read_checkpoint_particles(m_comm, m_restart_path, same, &recs));
  decomp::SlabPartition slabs;
  if (same) {
    slabs.set_cuts(m_restart.real_arrays["cuts"]);
    PetscCheck((int)slabs.cuts().size() == m_size + 1, m_comm, PETSC_ERR_FILE_UNEXPECTED, "-restart %s: /state/cuts has %d entries for %d ranks", m_restart_path.c_str(),
               (int)slabs.cuts().size(), m_size);
  } else {
    std::vector<Real> xs(recs.size()), ws(recs.size());
    for (std::size_t k = 0; k < recs.size(); ++k) xs[k] = recs[k].x, ws[k] = decomp::cost_weight((Kind)recs[k].kind);
    slabs.set_balanced(m_size, xs, ws);
  }
  auto &ps = m_integ.particles;
  for (const auto &r : recs)
    if (same || slabs.owner(r.x) == m_rank) ps.push_back(r);
  m_counts[0] = m_restart.ints["particles_fluid"], m_counts[1] = m_restart.ints["particles_wall"], m_counts[2] = m_restart.ints["particles_dummy"];
  PetscCall(m_integ.setup(m_comm, m_spec, slabs));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::restore_run_state()
{
  auto &S = m_restart;
  PetscFunctionBeginUser;
  PetscCheck(m_probes.set_memory(S.real_arrays["probe_memory"]), m_comm, PETSC_ERR_FILE_UNEXPECTED,
             "-restart %s: the case's probes do not match the checkpoint's (probes cannot be changed on a restart)", m_restart_path.c_str());
  std::vector<long long> lines = S.int_arrays["line_counters"];
  if (m_rank != 0) std::fill(lines.begin(), lines.end(), 0LL); // totals live on rank 0
  m_integ.set_line_counters(lines);
  m_ctx.step = (PetscInt)S.ints["step"];
  m_ctx.t = S.reals["t"], m_ctx.dt = S.reals["dt"], m_ctx.v_max = S.reals["v_max"];
  m_ctx.removed_total = (PetscInt)S.ints["removed_total"], m_ctx.penetrations_total = (PetscInt)S.ints["penetrations_total"];
  m_ctx.cfl_breaches = (PetscInt)S.ints["cfl_breaches"];
  m_ctx.wall_pushes = m_rank == 0 ? (PetscInt)S.ints["wall_pushes"] : 0;
  // older checkpoints have no collision counts: the totals then cover this segment only
  m_ctx.collisions_fluid = m_rank == 0 && S.ints.count("collisions_fluid") ? S.ints["collisions_fluid"] : 0;
  m_ctx.collisions_solid = m_rank == 0 && S.ints.count("collisions_solid") ? S.ints["collisions_solid"] : 0;
  // nor negative-pressure counts (session 30); the most negative value is global, on every rank
  m_ctx.negative_fluid = m_rank == 0 && S.ints.count("negative_fluid") ? S.ints["negative_fluid"] : 0;
  m_ctx.negative_wall = m_rank == 0 && S.ints.count("negative_wall") ? S.ints["negative_wall"] : 0;
  m_ctx.most_negative = S.reals.count("most_negative") ? S.reals["most_negative"] : 0;
  m_ctx.most_negative_t = S.reals.count("most_negative_t") ? S.reals["most_negative_t"] : 0;
  m_ctx.velocity_jumps = S.ints.count("velocity_jumps") ? (PetscInt)S.ints["velocity_jumps"] : 0; // older checkpoints have none
  // a continuation counts with the first segment's ratio unless told otherwise
  if (!m_jump_ratio_set && S.reals.count("jump_ratio")) m_jump_ratio = S.reals["jump_ratio"], m_integ.set_jump_ratio(m_jump_ratio);
  m_integ.set_body_time(m_ctx.t);
  // A schedule continues where it stopped; one whose interval the restart changed (-set) starts
  // afresh on the new interval's grid, so -set output.snapshot_interval=... takes effect at once.
  // Checkpoints from before the intervals were stored keep the old schedules.
  const auto resume = [&](const char *next_key, const char *interval_key, Real interval) {
    const Real saved = S.reals.count(next_key) ? S.reals[next_key] : interval;
    if (!S.reals.count(interval_key) || S.reals[interval_key] == interval) return saved;
    if (interval <= 0) return m_ctx.t; // every step (time series): due at once
    return (std::floor(m_ctx.t / interval + 1e-9) + 1.0) * interval;
  };
  m_next_sample = resume("next_sample", "timeseries_interval", m_spec.output.timeseries_interval);
  m_next_snapshot = resume("next_snapshot", "snapshot_interval", m_spec.output.snapshot_interval);
  if (m_spec.output.checkpoint_interval > 0) {
    m_next_checkpoint = resume("next_checkpoint", "checkpoint_interval", m_spec.output.checkpoint_interval);
    while (m_next_checkpoint <= m_ctx.t) m_next_checkpoint += m_spec.output.checkpoint_interval;
  }
  m_particle_steps = S.ints["particle_steps"], m_ppe_its_total = S.ints["ppe_its_total"], m_ppe_its_max = S.ints["ppe_its_max"];
  m_ppe_rows_total = S.ints["ppe_rows_total"], m_ppe_resized = S.ints["ppe_resized"], m_ppe_reused = S.ints["ppe_reused"], m_ppe_fallbacks = S.ints["ppe_reuse_fallbacks"];
  m_ppe_stencil_steps = S.ints.count("ppe_stencil_steps") ? S.ints["ppe_stencil_steps"] : 0; // absent before the stencil operator
  m_ppe_pmat_fallbacks = S.ints.count("ppe_pmat_fallbacks") ? S.ints["ppe_pmat_fallbacks"] : 0;
  m_integ.ppe_solver().set_rest_left(S.ints.count("ppe_rest_left") ? (PetscInt)S.ints["ppe_rest_left"] : 0);
  m_fallback_first = S.ints["fallback_first"], m_fallback_none = S.ints["fallback_none"], m_fallback_surface = S.ints["fallback_surface"];
  m_dry_contact = S.ints["dry_contact"];
  m_sparse_surface = S.ints.count("sparse_surface") ? S.ints["sparse_surface"] : 0;
  m_surface_row_fallbacks = S.ints.count("surface_row_fallbacks") ? S.ints["surface_row_fallbacks"] : 0;
  m_ctx.rebalances = (PetscInt)S.ints["rebalances"];
  m_ctx.imbalance = std::max(1.0, S.reals["imbalance"]), m_ctx.work_imbalance = std::max(1.0, S.reals["work_imbalance"]);
  m_imbalance_sum = S.reals["imbalance_sum"], m_imbalance_max = std::max(1.0, S.reals["imbalance_max"]);
  m_work_imbalance_sum = S.reals["work_imbalance_sum"], m_work_imbalance_max = std::max(1.0, S.reals["work_imbalance_max"]);
  m_csv_rows = S.ints["timeseries_rows"];
  m_wall_before = S.reals["wall_time_total"];
  m_segment = S.ints["segment"] + 1;
  if (m_calibration_note.empty()) m_calibration_note = S.strings["calibration_note"];
  // the snapshot index continues only where the earlier snapshots are (the same directory)
  std::vector<io::SnapshotWriter::Entry> hist;
  const auto &hs = S.int_arrays["snapshot_step"], &hn = S.int_arrays["snapshot_n"];
  const auto &ht = S.real_arrays["snapshot_t"];
  std::error_code ec;
  const bool same_dir = std::filesystem::equivalent(m_out, m_restart_dir, ec);
  for (std::size_t k = 0; same_dir && k < hs.size() && k < hn.size() && k < ht.size(); ++k)
    if (hs[k] <= m_ctx.step) hist.push_back({(PetscInt)hs[k], ht[k], hn[k]});
  m_snapshots.set_history(hist);
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::open_timeseries()
{
  PetscFunctionBeginUser;
  std::string why;
  const std::string path = m_out + "/timeseries.csv";
  if (m_rank == 0) {
    std::vector<std::string> cols = {"t"};
    if (m_spec.wave.has_time_origin) cols.push_back("t_lab");
    cols.insert(cols.end(), {"step", "dt", "ppe_iterations", "fluid", "removed", "imbalance"});
    if (m_integ.paddle()) cols.insert(cols.end(), {"paddle.x", "paddle.u"});
    cols.insert(cols.end(), m_probes.names().begin(), m_probes.names().end());
    m_runfile.setup(m_out + "/run.h5", cols);
    if (m_restart_path.empty()) {
      m_csv = std::fopen(path.c_str(), "w");
      for (std::size_t c = 0; m_csv && c < cols.size(); ++c) std::fprintf(m_csv, "%s%s", c ? "," : "", cols[c].c_str());
      if (m_csv) std::fprintf(m_csv, "\n");
      else why = "cannot write " + path;
    } else if (!m_runfile.load(m_restart_dir + "/run.h5", (std::size_t)m_csv_rows, &why) && std::filesystem::exists(m_restart_dir + "/run.h5")) {
      why = "-restart: " + why;
    } else {
      why.clear(); // without an earlier run.h5 its rows come from the CSV below (9 digits)
      // keep the header and the rows up to the checkpoint; rows the interrupted run wrote after
      // it are written again by the continuation
      std::ifstream in(m_restart_dir + "/timeseries.csv");
      std::string line, kept;
      long long rows = -1;
      const bool from_csv = m_runfile.rows() == 0;
      while (rows < m_csv_rows && std::getline(in, line)) {
        kept += line + "\n", ++rows;
        if (from_csv && rows > 0) {
          m_row.clear();
          std::istringstream cells(line);
          for (std::string cell; std::getline(cells, cell, ',');) m_row.push_back(std::strtod(cell.c_str(), nullptr));
          m_runfile.append(m_row);
        }
      }
      in.close();
      if (rows < m_csv_rows) {
        why = "-restart: " + m_restart_dir + "/timeseries.csv has " + std::to_string(std::max(rows, 0LL)) + " rows; the checkpoint needs its first " +
              std::to_string(m_csv_rows);
      } else {
        const std::string tmp = path + ".tmp";
        std::ofstream(tmp) << kept;
        std::error_code ec;
        std::filesystem::rename(tmp, path, ec);
        m_csv = ec ? nullptr : std::fopen(path.c_str(), "a");
        if (!m_csv) why = "cannot write " + path;
      }
    }
  }
  PetscCall(collective_check(m_comm, !why.empty(), why, PETSC_ERR_FILE_OPEN));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::negative_pressure_totals(const time::StepContext &ctx, NegativePressure *out) const
{
  PetscFunctionBeginUser;
  long long counts[2] = {ctx.negative_fluid, ctx.negative_wall};
  PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, counts, 2, MPI_LONG_LONG, MPI_SUM, m_comm));
  // the most negative value and its time from the rank that holds it (ties: the lowest rank)
  struct {
    double value;
    int rank;
  } mine{(double)ctx.most_negative, m_rank}, least;
  PetscCallMPI(MPI_Allreduce(&mine, &least, 1, MPI_DOUBLE_INT, MPI_MINLOC, m_comm));
  double t = (double)ctx.most_negative_t;
  PetscCallMPI(MPI_Bcast(&t, 1, MPI_DOUBLE, least.rank, m_comm));
  *out = {counts[0], counts[1], (Real)least.value, (Real)t};
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::make_state(const time::StepContext &ctx, const std::vector<long long> &lines_local, io::RunState *st)
{
  PetscFunctionBeginUser;
  io::RunState &S = *st;
  std::vector<long long> lines(lines_local.size());
  PetscCallMPI(MPI_Allreduce(lines_local.data(), lines.data(), (int)lines.size(), MPI_LONG_LONG, MPI_SUM, m_comm));
  long long pushes = ctx.wall_pushes, pushes_total = 0;
  PetscCallMPI(MPI_Allreduce(&pushes, &pushes_total, 1, MPI_LONG_LONG, MPI_SUM, m_comm));
  long long coll[2] = {ctx.collisions_fluid, ctx.collisions_solid};
  PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, coll, 2, MPI_LONG_LONG, MPI_SUM, m_comm));
  S.ints["collisions_fluid"] = coll[0], S.ints["collisions_solid"] = coll[1];
  NegativePressure neg;
  PetscCall(negative_pressure_totals(ctx, &neg));
  S.ints["negative_fluid"] = neg.fluid, S.ints["negative_wall"] = neg.wall;
  S.reals["most_negative"] = neg.most, S.reals["most_negative_t"] = neg.most_t;
  S.strings["case_yaml"] = m_resolved_yaml;
  S.strings["case_file"] = m_spec.source_file;
  S.strings["version"] = version_string, S.strings["git_sha"] = git_sha;
  S.strings["calibration_note"] = m_calibration_note;
  S.strings["written"] = utc_now();
  S.ints["step"] = ctx.step, S.ints["removed_total"] = ctx.removed_total, S.ints["penetrations_total"] = ctx.penetrations_total;
  S.ints["cfl_breaches"] = ctx.cfl_breaches, S.ints["wall_pushes"] = pushes_total, S.ints["velocity_jumps"] = ctx.velocity_jumps;
  S.reals["t"] = ctx.t, S.reals["dt"] = ctx.dt, S.reals["v_max"] = ctx.v_max, S.reals["jump_ratio"] = m_jump_ratio;
  S.reals["next_sample"] = m_next_sample, S.reals["next_snapshot"] = m_next_snapshot, S.reals["next_checkpoint"] = m_next_checkpoint;
  S.reals["timeseries_interval"] = m_spec.output.timeseries_interval, S.reals["snapshot_interval"] = m_spec.output.snapshot_interval;
  S.reals["checkpoint_interval"] = m_spec.output.checkpoint_interval;
  S.ints["particles_fluid"] = m_counts[0], S.ints["particles_wall"] = m_counts[1], S.ints["particles_dummy"] = m_counts[2];
  S.ints["particle_steps"] = m_particle_steps, S.ints["ppe_its_total"] = m_ppe_its_total, S.ints["ppe_its_max"] = m_ppe_its_max;
  S.ints["ppe_rows_total"] = m_ppe_rows_total, S.ints["ppe_resized"] = m_ppe_resized, S.ints["ppe_reused"] = m_ppe_reused, S.ints["ppe_reuse_fallbacks"] = m_ppe_fallbacks;
  S.ints["ppe_stencil_steps"] = m_ppe_stencil_steps;
  S.ints["ppe_pmat_fallbacks"] = m_ppe_pmat_fallbacks, S.ints["ppe_rest_left"] = m_integ.ppe_solver().rest_left();
  S.ints["fallback_first"] = m_fallback_first, S.ints["fallback_none"] = m_fallback_none, S.ints["fallback_surface"] = m_fallback_surface;
  S.ints["dry_contact"] = m_dry_contact, S.ints["sparse_surface"] = m_sparse_surface, S.ints["rebalances"] = ctx.rebalances;
  S.ints["surface_row_fallbacks"] = m_surface_row_fallbacks;
  S.reals["imbalance"] = ctx.imbalance, S.reals["work_imbalance"] = ctx.work_imbalance;
  S.reals["imbalance_sum"] = m_imbalance_sum, S.reals["imbalance_max"] = m_imbalance_max;
  S.reals["work_imbalance_sum"] = m_work_imbalance_sum, S.reals["work_imbalance_max"] = m_work_imbalance_max;
  S.ints["timeseries_rows"] = m_csv_rows, S.ints["segment"] = m_segment, S.ints["ranks"] = m_size;
  // every rank measures its own clock; rank 0's is the run's
  double wall = m_wall_before + (MPI_Wtime() - m_run_start);
  PetscCallMPI(MPI_Bcast(&wall, 1, MPI_DOUBLE, 0, m_comm));
  S.reals["wall_time_total"] = wall;
  S.real_arrays["cuts"] = m_integ.slabs().cuts();
  S.real_arrays["probe_memory"] = m_probes.memory();
  S.int_arrays["line_counters"] = lines;
  auto &hs = S.int_arrays["snapshot_step"], &hn = S.int_arrays["snapshot_n"];
  auto &ht = S.real_arrays["snapshot_t"];
  for (const auto &e : m_snapshots.history()) hs.push_back(e.step), hn.push_back(e.n), ht.push_back(e.t);
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::checkpoint(const std::string &file, const particles::ParticleStore &ps, const time::StepContext &ctx, const std::vector<long long> &lines_local)
{
  PetscFunctionBeginUser;
  io::RunState st;
  PetscCall(make_state(ctx, lines_local, &st));
  // run.h5 first: it must hold at least the rows the checkpoint counts when a crash comes between
  const bool ok = m_rank != 0 || m_runfile.write(m_spec.name, "running", provenance_json(), "{}", m_resolved_yaml);
  PetscCall(collective_check(m_comm, !ok, "cannot write " + m_out + "/run.h5", PETSC_ERR_FILE_WRITE));
  io::CheckpointOptions opt;
  opt.kill_before_rename = ++m_checkpoints == m_kill_in_checkpoint;
  PetscCall(io::write_checkpoint(m_comm, m_out + "/" + file, ps, st, opt));
  m_last_checkpoint_wall = MPI_Wtime();
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::sample_and_write(bool force_snapshot)
{
  PetscFunctionBeginUser;
  const Real eps = 1e-9 * m_spec.time.dt;
  if (force_snapshot || m_ctx.t + eps >= m_next_sample) {
    PetscCall(m_probes.sample(m_integ, m_ctx.t));
    long long n_fluid = 0;
    for (std::size_t i = 0; i < m_integ.particles.n_owned; ++i) n_fluid += (Kind)m_integ.particles.kind[i] == Kind::fluid;
    PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, &n_fluid, 1, MPI_LONG_LONG, MPI_SUM, m_comm));
    if (m_csv) {
      std::fprintf(m_csv, "%.9g,", (double)m_ctx.t);
      if (m_spec.wave.has_time_origin) std::fprintf(m_csv, "%.9g,", (double)(m_ctx.t - m_time_origin));
      std::fprintf(m_csv, "%lld,%.6g,%lld,%lld,%lld,%.9g", (long long)m_ctx.step, (double)m_ctx.dt, (long long)m_ctx.ppe.iterations, n_fluid, (long long)m_ctx.removed_total,
                   (double)m_ctx.imbalance);
      if (m_integ.paddle()) std::fprintf(m_csv, ",%.12g,%.9g", (double)m_integ.paddle_position(m_ctx.t), (double)m_integ.paddle_velocity(m_ctx.t));
      for (Real v : m_probes.values()) std::fprintf(m_csv, ",%.9g", (double)v);
      std::fprintf(m_csv, "\n");
      std::fflush(m_csv);
      // the same row at full precision for run.h5
      m_row.clear();
      m_row.push_back(m_ctx.t);
      if (m_spec.wave.has_time_origin) m_row.push_back(m_ctx.t - m_time_origin);
      m_row.insert(m_row.end(), {(double)m_ctx.step, m_ctx.dt, (double)m_ctx.ppe.iterations, (double)n_fluid, (double)m_ctx.removed_total, m_ctx.imbalance});
      if (m_integ.paddle()) m_row.insert(m_row.end(), {m_integ.paddle_position(m_ctx.t), m_integ.paddle_velocity(m_ctx.t)});
      m_row.insert(m_row.end(), m_probes.values().begin(), m_probes.values().end());
      m_runfile.append(m_row);
    }
    ++m_csv_rows;
    // interval 0 means every step: the next sample is due at once
    const Real every = m_spec.output.timeseries_interval;
    if (every > 0)
      while (m_next_sample <= m_ctx.t + eps) m_next_sample += every;
  }
  const bool periodic = m_spec.output.snapshot_interval > 0 && m_ctx.t + eps >= m_next_snapshot;
  if (force_snapshot || periodic) {
    PetscCall(PetscLogStagePush(events::stage_output));
    PetscCall(m_snapshots.write(m_comm, m_integ.particles, &m_integ.density(), m_ctx.step, m_ctx.t));
    PetscCall(PetscLogStagePop());
    if (m_spec.output.snapshot_interval > 0)
      while (m_next_snapshot <= m_ctx.t + eps) m_next_snapshot += m_spec.output.snapshot_interval;
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::monitor(double wall_start)
{
  PetscFunctionBeginUser;
  const int every = m_spec.output.monitor_every;
  if (!m_monitor || every <= 0 || m_ctx.step % every) PetscFunctionReturn(PETSC_SUCCESS);
  // a continuation's clock starts at its checkpoint: the rate is this segment's
  const double elapsed = MPI_Wtime() - wall_start, span = m_spec.time.end - m_t_segment_start;
  const double frac = span > 0 ? (m_ctx.t - m_t_segment_start) / span : 1.0;
  const double eta = frac > 0 ? elapsed * (1 - frac) / frac : 0;
  PetscCall(PetscPrintf(m_comm, "step %6" PetscInt_FMT "  t %.4f  dt %.2e  ppe %3" PetscInt_FMT " its  |v|max %.3f  fallbacks %" PetscInt_FMT "  ETA %02d:%02d:%02d\n", m_ctx.step,
                        (double)m_ctx.t, (double)m_ctx.dt, m_ctx.ppe.iterations, (double)m_ctx.v_max, m_ctx.surface_fallbacks, (int)(eta / 3600),
                        (int)(eta / 60) % 60, (int)eta % 60));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::run()
{
  PetscFunctionBeginUser;
  const double wall_start = MPI_Wtime();
  m_run_start = wall_start;
  m_t_segment_start = m_ctx.t;
  m_step_segment_start = m_ctx.step;
  g_in_time_loop = 1;
  PetscCall(PetscLogStagePush(events::stage_timeloop));
  // a continuation's first state is the checkpoint's, already sampled and written by the run it continues
  if (m_restart_path.empty()) PetscCall(sample_and_write(true));
  PetscErrorCode ierr = PETSC_SUCCESS;
  bool interrupted = false, output_failed = false;
  const Real eps = 1e-9 * m_spec.time.dt;
  while (m_ctx.t < m_spec.time.end * (1 - 1e-12) && (m_max_steps < 0 || m_ctx.step < m_max_steps)) {
    long long n_local = (long long)m_integ.particles.n_owned, n_global = 0;
    // the state at the start of the step, kept for checkpoint_before_failure.h5
    m_good.copy_owned_from(m_integ.particles);
    m_good_ctx = m_ctx;
    m_good_lines = m_integ.line_counters();
    // PETSc's default handler ends every rank but 0 on a collective error; return instead, so all
    // ranks write the failure summary and the last state together
    PetscCall(PetscPushErrorHandler(PetscReturnErrorHandler, nullptr));
    ierr = m_integ.choose_dt(m_ctx);
    if (!ierr && m_ctx.dt > 0) ierr = m_integ.step(m_ctx);
    PetscCall(PetscPopErrorHandler());
    // Our checks fail on all ranks together; anything else (an allocation, a library) may fail
    // on one rank only, and then the ranks cannot meet in the same collectives again.
    PetscErrorCode any = ierr;
    PetscCallMPI(MPI_Allreduce(&ierr, &any, 1, MPI_INT, MPI_MAX, m_comm));
    if (any && !ierr) ierr = any;
    if (any) {
      PetscMPIInt all_failed = 0, failed = ierr ? 1 : 0;
      PetscCallMPI(MPI_Allreduce(&failed, &all_failed, 1, MPI_INT, MPI_MIN, m_comm));
      if (!all_failed) {
        PetscCall(PetscPrintf(PETSC_COMM_SELF, "cpm_petsc: rank %d failed alone at step %" PetscInt_FMT "; aborting the job\n", m_rank, m_ctx.step));
        PetscCallMPI(MPI_Abort(m_comm, 3));
      }
      PetscCall(m_integ.report_jumps(m_ctx)); // the failing step's jumps, before its state is undone
      m_integ.abandon_step();
    }
    if (ierr || m_ctx.dt <= 0) break;
    PetscCallMPI(MPI_Allreduce(&n_local, &n_global, 1, MPI_LONG_LONG, MPI_SUM, m_comm));
    m_particle_steps += n_global, m_segment_particle_steps += n_global;
    m_ppe_its_total += m_ctx.ppe.iterations;
    m_ppe_its_max = std::max<long long>(m_ppe_its_max, m_ctx.ppe.iterations);
    m_ppe_rows_total += m_ctx.ppe.rows_global, m_ppe_resized += m_ctx.ppe.resized, m_ppe_reused += m_ctx.ppe.reused, m_ppe_fallbacks += m_ctx.ppe.reuse_fallback;
    m_ppe_stencil_steps += m_ctx.ppe.stencil_operator;
    m_ppe_pmat_fallbacks += m_ctx.ppe.pmat_fallback;
    m_migrated += m_ctx.n_moved;
    m_fallback_first += m_ctx.stencil_first, m_fallback_none += m_ctx.stencil_none, m_fallback_surface += m_ctx.surface_fallbacks;
    m_dry_contact += m_ctx.dry_contact, m_sparse_surface += m_ctx.sparse_surface, m_surface_row_fallbacks += m_ctx.surface_row_fallbacks;
    m_imbalance_sum += m_ctx.imbalance, m_imbalance_max = std::max<double>(m_imbalance_max, m_ctx.imbalance);
    m_work_imbalance_sum += m_ctx.work_imbalance, m_work_imbalance_max = std::max<double>(m_work_imbalance_max, m_ctx.work_imbalance);
    // an output that fails (a full disk) stops the run like a numerical fault, on every rank
    PetscCall(PetscPushErrorHandler(PetscReturnErrorHandler, nullptr));
    ierr = sample_and_write(false);
    PetscCall(PetscPopErrorHandler());
    if (ierr) {
      output_failed = true;
      break;
    }
    PetscCall(monitor(wall_start));
    // a signal, or rank 0's wall clock, decides for all ranks together
    int due[2] = {g_signal != 0, m_rank == 0 && m_spec.output.checkpoint_wall_interval > 0 && MPI_Wtime() - m_last_checkpoint_wall >= m_spec.output.checkpoint_wall_interval};
    PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, due, 2, MPI_INT, MPI_MAX, m_comm));
    const bool sim_due = m_spec.output.checkpoint_interval > 0 && m_ctx.t + eps >= m_next_checkpoint;
    if (sim_due)
      while (m_next_checkpoint <= m_ctx.t + eps) m_next_checkpoint += m_spec.output.checkpoint_interval;
    if (due[0]) {
      interrupted = true;
      break;
    }
    if (due[1] || sim_due) {
      PetscCall(PetscPushErrorHandler(PetscReturnErrorHandler, nullptr));
      ierr = checkpoint("checkpoint.h5", m_integ.particles, m_ctx, m_integ.line_counters());
      PetscCall(PetscPopErrorHandler());
      if (ierr) {
        output_failed = true;
        break;
      }
    }
  }
  PetscCall(PetscLogStagePop());
  g_in_time_loop = 0;
  const double wall = MPI_Wtime() - wall_start;
  if (ierr) {
    const char *text = nullptr;
    char *specific = nullptr;
    PetscErrorMessage(ierr, &text, &specific);
    m_status = "failed";
    m_failure = specific ? specific : (text ? text : "unknown error");
    PetscCall(PetscPrintf(m_comm, "cpm_petsc: run FAILED at step %" PetscInt_FMT ", t = %g: %s\n", m_ctx.step, (double)m_ctx.t, m_failure.c_str()));
    // the failing step's starting state, to continue from with other settings; checkpoint.h5
    // (the last periodic one) is left as it was. After an output failure nothing more is
    // written but the summary: the earlier outputs stay as they are.
    if (!output_failed) {
      PetscCall(checkpoint("checkpoint_before_failure.h5", m_good, m_good_ctx, m_good_lines));
      PetscCall(PetscPrintf(m_comm, "cpm_petsc: the state at the start of the failed step is in %s/checkpoint_before_failure.h5\n", m_out.c_str()));
    }
  } else {
    m_status = interrupted ? "interrupted" : "completed";
  }
  // the final (or crash) state is always kept
  if (!output_failed && m_snapshots.last_step() != m_ctx.step) PetscCall(m_snapshots.write(m_comm, m_integ.particles, &m_integ.density(), m_ctx.step, m_ctx.t));
  // the end state too, so that a run can be extended (-restart with a later time.end)
  if (!ierr) PetscCall(checkpoint("checkpoint.h5", m_integ.particles, m_ctx, m_integ.line_counters()));
  if (interrupted)
    PetscCall(PetscPrintf(m_comm, "cpm_petsc: signal %d: checkpoint written at step %" PetscInt_FMT ", t = %g; continue with -restart %s/checkpoint.h5\n", (int)g_signal,
                          m_ctx.step, (double)m_ctx.t, m_out.c_str()));
  if (m_csv) std::fclose(m_csv), m_csv = nullptr;
  m_ended = utc_now();
  PetscCall(write_summary(wall));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::pack_fill()
{
  const time::PackingReport &r = m_packing;
  PetscFunctionBeginUser;
  PetscCall(m_integ.pack(&m_packing));
  m_packed = true;
  PetscCall(PetscPrintf(m_comm,
                        "packing: %" PetscInt_FMT " iterations (%s; last shifts: largest %.2e l0 below the surface region, %.2e anywhere, rms %.2e), %.1f s; density error rms %.2e / max %.2e -> %.2e / %.2e packed -> %.2e / %.2e with "
                        "%" PetscInt_FMT " fitted volumes in [%.4f, %.4f]\n",
                        r.iterations, r.converged ? "converged" : "the iteration limit", (double)r.last_shift_interior, (double)r.last_shift, (double)r.last_shift_rms, r.wall_time, (double)r.error_before[0], (double)r.error_before[1],
                        (double)r.error_packed[0], (double)r.error_packed[1], (double)r.error_final[0], (double)r.error_final[1], r.fitted, (double)r.vol_min,
                        (double)r.vol_max));
  PetscFunctionReturn(PETSC_SUCCESS);
}

std::string Simulation::provenance_json() const
{
  // what produced these numbers: code, libraries, machine, the case and the solver options
  char host[256] = "";
  gethostname(host, sizeof host - 1);
  char mpi_lib[MPI_MAX_LIBRARY_VERSION_STRING] = "";
  int len = 0;
  MPI_Get_library_version(mpi_lib, &len);
  std::string mpi(mpi_lib);
  if (auto nl = mpi.find_first_of("\n,"); nl != std::string::npos) mpi.resize(nl);
  unsigned h5maj = 0, h5min = 0, h5rel = 0;
  H5get_libversion(&h5maj, &h5min, &h5rel);
  char petsc_ver[128] = "";
  PetscGetVersion(petsc_ver, sizeof petsc_ver);
  char *opts = nullptr;
  PetscOptionsGetAll(nullptr, &opts);
  KSPType ksp_type = nullptr;
  PCType pc_type = nullptr;
  PC pc;
  const ppe::PpeSolver &ppe = const_cast<time::Integrator &>(m_integ).ppe_solver();
  KSP ksp = ppe.ksp();
  if (ksp) {
    KSPGetType(ksp, &ksp_type);
    if (!KSPGetPC(ksp, &pc)) PCGetType(pc, &pc_type);
  }
  std::ostringstream o;
  o << "{\"code\": \"cpm-petsc\", \"version\": \"" << version_string << "\", \"git_sha\": \"" << git_sha << "\", \"ranks\": " << m_size
    << ", \"host\": \"" << json_escape(host) << "\", \"petsc\": \"" << json_escape(petsc_ver) << "\", \"hypre\": \"" << HYPRE_RELEASE_VERSION
    << "\", \"stencil_precision\": \"" << wls::coef_precision << "\", \"hdf5\": \"" << h5maj << "." << h5min << "." << h5rel << "\", \"mpi\": \"" << json_escape(mpi) << "\", \"command_line\": \"" << json_escape(m_command_line)
    << "\", \"petsc_options\": \"" << json_escape(opts ? opts : "") << "\", \"ppe_operator\": \"" << ppe.operator_option() << "\", \"ppe_ksp_type\": \"" << (ksp_type ? ksp_type : "") << "\", \"ppe_pc_type\": \""
    << (pc_type ? pc_type : "") << "\", \"started\": \"" << m_started << "\", \"ended\": \"" << m_ended << "\", \"status\": \"" << m_status
    << "\", \"segment\": " << m_segment << ", \"restarted_from\": \"" << json_escape(m_restart_path) << "\", \"resolved_case\": \"resolved_case.yaml\"}";
  PetscFree(opts);
  return o.str();
}

Real Simulation::probe_max(const std::string &column) const
{
  const auto &n = m_probes.names();
  for (std::size_t q = 0; q < n.size(); ++q)
    if (n[q] == column) return m_probes.maxima()[q];
  return 0;
}

PetscErrorCode Simulation::write_summary(double wall_s)
{
  PetscFunctionBeginUser;
  struct Phase {
    const char *name;
    PetscLogEvent ev;
  };
  PetscLogEvent ksp_solve, pc_setup;
  PetscCall(PetscLogEventGetId("KSPSolve", &ksp_solve));
  PetscCall(PetscLogEventGetId("PCSetUp", &pc_setup));
  const Phase phases[] = {{"migrate", events::migrate},      {"halo_build", events::halo_build},  {"halo_update", events::halo_update},
                          {"neighbors", events::neigh_build}, {"free_surface", events::free_surface}, {"stencils", events::wls_build},
                          {"predictor", events::predictor},   {"ppe_assembly", events::ppe_assemble}, {"ppe_pc_setup", pc_setup},
                          {"ppe_ksp_solve", ksp_solve},       {"corrector", events::corrector},     {"regularisation", events::regularise},
                          {"probes", events::probes},         {"output", events::write}};
  std::ostringstream ph, comm;
  double ppe_solve_time = 0;
  bool first = true;
  // bytes and messages sent per time step, summed over the ranks (PETSc's log counts our own MPI
  // calls too, through petsclog.h): the communication volume against rank count (performance.md)
  const double seg_steps = std::max<double>(1.0, (double)(m_ctx.step - m_step_segment_start));
  double comm_total[2] = {0, 0};
  for (const auto &p : phases) {
    double t_sum = 0, sent[2] = {0, 0};
    for (PetscLogStage s : {events::stage_setup, events::stage_timeloop, events::stage_output}) {
      PetscEventPerfInfo info;
      PetscCall(PetscLogEventGetPerfInfo(s, p.ev, &info));
      t_sum += info.time;
      // PETSc adds sends and receives alike: half is what went over the wire
      if (s == events::stage_timeloop) sent[0] = 0.5 * info.messageLength, sent[1] = 0.5 * info.numMessages;
    }
    // migration goes through MPI_Alltoallv, which PETSc's log counts only in part: count the
    // records that moved instead (m_migrated is global, so rank 0 alone adds it)
    if (p.ev == events::migrate) sent[0] = m_rank == 0 ? (double)m_migrated * sizeof(particles::ParticleRecord) : 0.0, sent[1] = 0;
    PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, sent, 2, MPI_DOUBLE, MPI_SUM, m_comm));
    // every point-to-point message PETSc sees is inside one of these five (the halo updates nest
    // in the predictor, the free surface and the regularisation events; PETSc logs PCSetUp
    // outside KSPSolve)
    if (p.ev == events::migrate || p.ev == events::halo_build || p.ev == events::halo_update || p.ev == ksp_solve || p.ev == pc_setup) {
      comm << (comm.tellp() > 0 ? ", " : "") << "\"" << p.name << "\": {\"bytes\": " << num(sent[0] / seg_steps) << ", \"messages\": " << num(sent[1] / seg_steps) << "}";
      comm_total[0] += sent[0] / seg_steps, comm_total[1] += sent[1] / seg_steps;
    }
    double t_max = 0;
    PetscCallMPI(MPI_Allreduce(&t_sum, &t_max, 1, MPI_DOUBLE, MPI_MAX, m_comm));
    if (p.ev == events::ppe_solve || p.ev == ksp_solve) ppe_solve_time = std::max(ppe_solve_time, t_max);
    ph << (first ? "" : ", ") << "\"" << p.name << "\": " << num(t_max);
    first = false;
  }
  comm << (comm.tellp() > 0 ? ", " : "") << "\"total\": {\"bytes\": " << num(comm_total[0]) << ", \"messages\": " << num(comm_total[1]) << "}";
  struct rusage ru;
  getrusage(RUSAGE_SELF, &ru);
  double rss = (double)ru.ru_maxrss * 1024.0, rss_sum = 0;
  PetscCallMPI(MPI_Allreduce(&rss, &rss_sum, 1, MPI_DOUBLE, MPI_SUM, m_comm));
  // the same peak with the libraries' shared pages counted once per job, not once per rank
  const MemoryReading mem = read_memory();
  double mem_sums[5] = {mem.hwm, proportional_peak(mem), mem.pss, mem.pss_anon, mem.ok ? 0.0 : 1.0};
  PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, mem_sums, 5, MPI_DOUBLE, MPI_SUM, m_comm));
  m_memory_json = mem_sums[4] > 0 ? std::string("null") : memory_json(mem_sums);
  long long n_now[3] = {0, 0, 0};
  for (std::size_t i = 0; i < m_integ.particles.n_owned; ++i) ++n_now[(int)m_integ.particles.kind[i]];
  PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, n_now, 3, MPI_LONG_LONG, MPI_SUM, m_comm));
  long long pushes = m_ctx.wall_pushes;
  PetscCallMPI(MPI_Allreduce(&pushes, &m_wall_pushes_total, 1, MPI_LONG_LONG, MPI_SUM, m_comm));
  m_collisions_total[0] = m_ctx.collisions_fluid, m_collisions_total[1] = m_ctx.collisions_solid;
  PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, m_collisions_total, 2, MPI_LONG_LONG, MPI_SUM, m_comm));
  PetscCall(negative_pressure_totals(m_ctx, &m_negative));
  bool written = true;
  if (m_rank == 0) written = write_summary_file(wall_s, ph.str(), comm.str(), ppe_solve_time, rss_sum, n_now);
  PetscCall(collective_check(m_comm, !written, "cannot write " + m_out + "/summary.json", PETSC_ERR_FILE_WRITE));
  PetscFunctionReturn(PETSC_SUCCESS);
}

std::string Simulation::memory_json(const double sums[4]) const
{
  const double n = (double)std::max(1LL, m_counts[0] + m_counts[1] + m_counts[2]);
  std::ostringstream o;
  o << "{\"peak_rss_bytes\": " << num(sums[0]) << ", \"peak_proportional_bytes\": " << num(sums[1]) << ", \"proportional_bytes_per_particle\": "
    << num(sums[1] / n) << ", \"end_pss_bytes\": " << num(sums[2]) << ", \"end_anonymous_bytes\": " << num(sums[3]) << "}";
  return o.str();
}

bool Simulation::write_summary_file(double wall_s, const std::string &phases, const std::string &comm, double ppe_solve_time, double rss_sum, const long long n_now[3])
{
  const long long steps = m_ctx.step;
  std::ostringstream js;
  js << "{\n  \"case\": \"" << json_escape(m_spec.name) << "\",\n  \"case_file\": \"" << json_escape(m_spec.source_file) << "\",\n";
  js << "  \"version\": \"" << version_string << "\",\n  \"git_sha\": \"" << git_sha << "\",\n  \"ranks\": " << m_size << ",\n";
  js << "  \"particles\": {\"fluid\": " << m_counts[0] << ", \"wall\": " << m_counts[1] << ", \"dummy\": " << m_counts[2] << ", \"fluid_final\": " << n_now[0] << "},\n";
  js << "  \"l0\": " << num(m_spec.resolution.l0) << ",\n  \"steps\": " << steps << ",\n  \"t_end\": " << num(m_ctx.t) << ",\n";
  js << "  \"wall_time_s\": " << num(wall_s) << ",\n  \"wall_time_total_s\": " << num(m_wall_before + wall_s) << ",\n";
  js << "  \"provenance\": " << provenance_json() << ",\n";
  js << "  \"particle_steps_per_s\": " << num(wall_s > 0 ? m_segment_particle_steps / wall_s : 0) << ",\n";
  js << "  \"particle_steps_per_s_per_core\": " << num(wall_s > 0 ? m_segment_particle_steps / wall_s / m_size : 0) << ",\n";
  js << "  \"memory_bytes_per_particle\": " << num(rss_sum / std::max(1LL, m_counts[0] + m_counts[1] + m_counts[2])) << ",\n";
  js << "  \"memory\": " << m_memory_json << ",\n";
  js << "  \"ppe\": {\"mean_iterations\": " << num(steps ? (double)m_ppe_its_total / steps : 0) << ", \"max_iterations\": " << m_ppe_its_max
     << ", \"solve_time_s\": " << num(ppe_solve_time) << ", \"mean_rows\": " << num(steps ? (double)m_ppe_rows_total / steps : 0)
     << ", \"stencil_operator_steps\": " << m_ppe_stencil_steps << ", \"resized_steps\": " << m_ppe_resized << ", \"reused_steps\": " << m_ppe_reused << ", \"reuse_fallbacks\": " << m_ppe_fallbacks
     << ", \"pmat_fallbacks\": " << m_ppe_pmat_fallbacks << "},\n";
  js << "  \"phases_s\": {" << phases << "},\n";
  js << "  \"communication_per_step\": {" << comm << "},\n";
  js << "  \"removed_particles\": " << m_ctx.removed_total << ",\n  \"penetrations\": " << m_ctx.penetrations_total << ",\n";
  js << "  \"cfl_breaches\": " << m_ctx.cfl_breaches << ",\n";
  js << "  \"wall_pushes\": " << m_wall_pushes_total << ",\n";
  js << "  \"collisions\": {\"fluid_pairs\": " << m_collisions_total[0] << ", \"fluid_solid\": " << m_collisions_total[1] << "},\n";
  js << "  \"negative_pressure\": {\"clamped\": " << (m_spec.numerics.clamp_negative_pressure ? "true" : "false") << ", \"fluid_particle_steps\": " << m_negative.fluid
     << ", \"wall_particle_steps\": " << m_negative.wall << ", \"most_negative_pa\": " << num(m_negative.most) << ", \"most_negative_t\": " << num(m_negative.most_t)
     << "},\n";
  js << "  \"velocity_jumps\": {\"ratio\": " << num(m_jump_ratio) << ", \"count\": " << m_ctx.velocity_jumps << "},\n";
  if (m_ctx.reprojection_change > 0) // only with the study instrument -cpm_study_projections; not checkpointed, so over this segment
    js << "  \"study_reprojection_change\": " << num(m_ctx.reprojection_change / std::max<PetscInt>(1, m_ctx.step - m_step_segment_start)) << ",\n";
  {
    const double n = std::max(1.0, (double)m_ctx.step);
    js << "  \"balance\": {\"interval\": " << m_spec.balance.interval << ", \"threshold\": " << num(m_spec.balance.threshold) << ", \"rebalances\": " << m_ctx.rebalances
       << ", \"imbalance_mean\": " << num(m_ctx.step ? m_imbalance_sum / n : 1.0) << ", \"imbalance_max\": " << num(m_imbalance_max)
       << ", \"stencil_time_imbalance_mean\": " << num(m_ctx.step ? m_work_imbalance_sum / n : 1.0) << ", \"stencil_time_imbalance_max\": " << num(m_work_imbalance_max) << "},\n";
  }
  js << "  \"stencil_fallbacks\": {\"first_order\": " << m_fallback_first << ", \"none\": " << m_fallback_none << ", \"interior_to_surface\": " << m_fallback_surface
     << ", \"dry_wall_contact\": " << m_dry_contact << ", \"sparse_density\": " << m_sparse_surface << ", \"surface_row\": " << m_surface_row_fallbacks << "},\n";
  if (m_packed) {
    const time::PackingReport &r = m_packing;
    js << "  \"packing\": {\"iterations\": " << r.iterations << ", \"converged\": " << (r.converged ? "true" : "false") << ", \"last_shift_l0\": " << num(r.last_shift) << ", \"last_shift_rms_l0\": " << num(r.last_shift_rms) << ", \"last_shift_interior_l0\": " << num(r.last_shift_interior)
       << ", \"density_error_rms\": [" << num(r.error_before[0]) << ", " << num(r.error_packed[0]) << ", " << num(r.error_final[0]) << "], \"density_error_max\": ["
       << num(r.error_before[1]) << ", " << num(r.error_packed[1]) << ", " << num(r.error_final[1]) << "], \"fitted_volumes\": " << r.fitted
       << ", \"volume_min\": " << num(r.vol_min) << ", \"volume_max\": " << num(r.vol_max) << ", \"cg_iterations\": " << r.cg_iterations
       << ", \"wall_time_s\": " << num(r.wall_time) << "},\n";
  }
  js << "  \"status\": \"" << m_status << "\",\n";
  Real bulge_v = 0, bulge_ke = 0;
  if (m_spec.wave.type != casefile::WaveSpec::Type::none) {
    bulge_v = m_wave.bulge_volume(), bulge_ke = m_wave.bulge_kinetic_energy(m_spec.fluid.density);
    js << "  \"wave\": {\"type\": \"" << (m_integ.paddle() ? "paddle" : "solitary") << "\", \"H\": " << num(m_wave.H) << ", \"h\": " << num(m_wave.h)
       << ", \"input_height\": " << num(m_spec.wave.input_height) << ", \"k\": " << num(m_wave.k()) << ", \"c\": " << num(m_wave.c())
       << ", \"bulge_volume\": " << num(bulge_v) << ", \"bulge_ke\": " << num(bulge_ke);
    if (m_integ.paddle()) js << ", \"paddle_stroke\": " << num(m_integ.paddle()->stroke()) << ", \"paddle_duration\": " << num(m_integ.paddle()->duration());
    if (m_spec.wave.has_time_origin) js << ", \"time_origin_x\": " << num(m_spec.wave.time_origin_x) << ", \"time_origin\": " << num(m_time_origin);
    if (!m_calibration_note.empty()) js << ", \"calibration\": " << m_calibration_note;
    js << "},\n";
  }
  if (!m_failure.empty()) js << "  \"failure\": \"" << json_escape(m_failure) << "\",\n";
  js << "  \"results\": {";
  const auto &names = m_probes.names();
  for (std::size_t q = 0; q < names.size(); ++q) {
    js << (q ? ",\n    " : "\n    ") << "\"" << names[q] << "_max\": " << num(m_probes.maxima()[q]) << ", \"" << names[q] << "_min\": " << num(m_probes.minima()[q])
       << ", \"" << names[q] << "_final\": " << num(m_probes.values()[q]) << ", \"" << names[q] << "_t_max\": " << num(m_probes.time_of_max()[q]);
  }
  for (const auto &[key, value] : m_probes.outcomes(bulge_v, bulge_ke)) js << ",\n    \"" << key << "\": " << num(value);
  js << "\n  }\n}\n";
  const std::string path = m_out + "/summary.json", tmp = path + ".tmp";
  {
    std::ofstream f(tmp);
    f << js.str();
    if (!f.good()) return false;
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) return false;
  if (!m_runfile.write(m_spec.name, m_status, provenance_json(), js.str(), m_resolved_yaml))
    std::fprintf(stderr, "cpm_petsc: WARNING: %s/run.h5 not written (a full disk?); summary.json and timeseries.csv hold the results\n", m_out.c_str());
  std::printf("results: steps %lld, t_end %.4g s, wall %.2f s, %.3g particle-steps/s per core, PPE mean %.1f its, status %s\n", steps, (double)m_ctx.t, wall_s,
              wall_s > 0 ? m_segment_particle_steps / wall_s / m_size : 0.0, steps ? (double)m_ppe_its_total / steps : 0.0, m_status.c_str());
  return true;
}

} // namespace cpm::app

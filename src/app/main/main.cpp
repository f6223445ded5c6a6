/// \file main.cpp
/// \brief cpm_petsc: mpirun -n N cpm_petsc -case FILE.yaml [-out DIR] [-set key.path=value ...] [PETSc options]
///
/// With wave.calibration in the case, trial runs first drive the paddle until the crest has
/// passed the calibration gauge, scale the paddle's input height by target / measured crest, and
/// repeat until the crest is within the tolerance; the production run then uses that height and
/// records the correction in summary.json (wave.calibration). Trials write to OUT/calibration_N.
#include <cpm/app/simulation.hpp>
#include <cpm/ppe/ppe_solver.hpp>
#include <cpm/wave/solitary.hpp>
#include <cmath>
#include <sstream>

static const char help[] = "cpm-petsc: Consistent Particle Method solver for free-surface flows (2D, MPI).\n"
                           "Usage: mpirun -n N cpm_petsc -case FILE.yaml [-out DIR] [-set key.path=value ...] [PETSc options]\n";

namespace {
std::string num(double v)
{
  std::ostringstream o;
  o.precision(12);
  o << v;
  return o.str();
}

/// Trial runs until the crest at the gauge matches the target height. Returns the input height
/// to use (0 if the case does not calibrate) and a JSON note; *failed if a trial failed.
PetscErrorCode calibrate(int argc, char **argv, double *input_height, std::string *note, bool *input_ok, int *status)
{
  PetscFunctionBeginUser;
  *input_height = 0, *input_ok = true;
  PetscBool restart;
  PetscCall(PetscOptionsHasName(nullptr, nullptr, "-restart", &restart));
  if (restart) PetscFunctionReturn(PETSC_SUCCESS); // a continuation keeps the calibrated height of its case
  double h_in = 0, target = 0, tol = 0;
  int max_it = 0;
  std::string gauge;
  std::ostringstream trials;
  for (int it = 0;; ++it) {
    std::vector<std::string> ov;
    if (it > 0) ov.push_back("wave.input_height=" + num(h_in));
    if (it == 0) {
      // a first setup only to read the case: does it calibrate at all?
      cpm::app::Simulation probe;
      PetscCall(probe.read_only(argc, argv, input_ok));
      if (!*input_ok || !probe.spec().wave.calibration.enabled) PetscFunctionReturn(PETSC_SUCCESS);
      const auto &w = probe.spec().wave;
      h_in = w.input_height, target = w.height, tol = w.calibration.tolerance, max_it = w.calibration.max_iterations, gauge = w.calibration.gauge;
    }
    // end the trial once the crest has passed the gauge: its theoretical arrival plus half the
    // paddle's duration
    double x_g = 0;
    {
      cpm::app::Simulation peek;
      peek.add_overrides(ov, "");
      PetscCall(peek.read_only(argc, argv, input_ok));
      if (!*input_ok) PetscFunctionReturn(PETSC_SUCCESS);
      const auto &s = peek.spec();
      for (const auto &p : s.probes)
        if (p.name == gauge) x_g = p.x;
      const double z0 = s.flume.profile.front()[1];
      const cpm::wave::GoringPaddle pad(cpm::wave::SolitaryWave(h_in, s.flume.depth - z0, std::fabs(s.fluid.gravity[1])), s.flume.profile.front()[0]);
      ov.push_back("time.end=" + num(pad.crest_time(x_g) + 0.5 * pad.duration()));
    }
    cpm::app::Simulation trial;
    trial.add_overrides(ov, "/calibration_" + std::to_string(it));
    PetscCall(trial.setup(argc, argv, input_ok));
    if (!*input_ok) PetscFunctionReturn(PETSC_SUCCESS);
    PetscCall(trial.run());
    if (trial.exit_status() != 0) {
      *status = trial.exit_status();
      PetscCall(PetscPrintf(PETSC_COMM_WORLD, "cpm_petsc: calibration trial %d failed; see its summary.json\n", it));
      PetscFunctionReturn(PETSC_SUCCESS);
    }
    const double measured = trial.probe_max(gauge + ".eta");
    const double err = measured / target - 1.0;
    trials << (it ? ", " : "") << "{\"input_height\": " << num(h_in) << ", \"crest\": " << num(measured) << ", \"error\": " << num(err) << "}";
    PetscCall(PetscPrintf(PETSC_COMM_WORLD, "calibration %d: input H %.6g m gives crest %.6g m at %s (%+.2f%% of the target %.6g m)\n", it, h_in, measured, gauge.c_str(),
                          100 * err, target));
    const bool done = std::fabs(err) <= tol;
    if (done || it + 1 >= max_it || measured <= 0) {
      std::ostringstream o;
      o << "{\"gauge\": \"" << gauge << "\", \"target\": " << num(target) << ", \"input_height\": " << num(h_in) << ", \"correction\": " << num(h_in / target)
        << ", \"converged\": " << (done ? "true" : "false") << ", \"trials\": [" << trials.str() << "]}";
      *note = o.str();
      *input_height = h_in;
      if (!done) PetscCall(PetscPrintf(PETSC_COMM_WORLD, "WARNING: calibration did not reach %.2g%% in %d trials; running with input H %.6g m\n", 100 * tol, max_it, h_in));
      PetscFunctionReturn(PETSC_SUCCESS);
    }
    h_in *= target / measured;
  }
}

} // namespace

int main(int argc, char **argv)
{
  int status = 0;
  PetscCall(PetscInitialize(&argc, &argv, nullptr, help));
  PetscCall(PetscLogDefaultBegin());
  cpm::app::install_signal_handlers();
  {
    // the scope ends before PetscFinalize, so every PETSc object is destroyed first
    double h_in = 0;
    std::string note;
    bool input_ok = false;
    PetscBool help_only;
    PetscCall(PetscOptionsHasHelp(nullptr, &help_only));
    PetscCall(calibrate(argc, argv, &h_in, &note, &input_ok, &status));
    // -help lists the options (the application's, printed while the case was read; the PPE
    // solver's own and its KSP's and preconditioner's under ppe_, from a solver set up for it)
    // and runs nothing
    if (help_only) {
      cpm::ppe::PpeSolver ppe;
      PetscCall(ppe.setup(PETSC_COMM_WORLD));
      input_ok = false;
    }
    if (input_ok && status == 0) {
      cpm::app::Simulation sim;
      if (h_in > 0) sim.add_overrides({"wave.input_height=" + num(h_in)}, "");
      sim.set_calibration_note(note);
      PetscCall(sim.setup(argc, argv, &input_ok));
      if (input_ok) {
        PetscCall(sim.run());
        status = sim.exit_status();
      }
    }
    if (!input_ok) status = help_only ? 0 : 1;
  }
  PetscCall(PetscFinalize());
  return status;
}

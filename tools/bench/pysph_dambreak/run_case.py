"""Run PySPH 1.0b2's ``pysph.examples.dam_break_2d`` without its post_process.

The stock example's ``post_process`` needs matplotlib (not a PySPH
dependency) only to draw a plot, so we call ``app.run()`` and nothing else.

Usage::

    python run_case.py stock      [pysph options...]
    python run_case.py consistent [pysph options...]

``stock``       : the example exactly as shipped.  NOTE: it builds the
                  particle arrays with the module-level ``h = 1.3*0.03`` and
                  ``m = 1000*0.03**2`` whatever ``--dx`` is, so it is only
                  self-consistent at the default dx = 0.03.
``consistent``  : same example, but after the particles are created their
                  ``h`` is set to ``hdx*dx`` and ``m`` to ``rho0*dx**2`` (the
                  formulas the example uses for dx = 0.03), so h and m follow
                  ``--dx``.  At dx = 0.03 this is identical to ``stock``.
                  The schemes' own h0/h/dt already follow ``--dx`` through
                  ``DamBreak2D.configure_scheme`` (self.h = hdx*dx).
"""
import json
import os
import sys
import time

from pysph.examples import dam_break_2d as db


class Timed:
    """Mixin: time solve() in wall-clock and in this process's CPU time.

    PySPH's own .info ``cpu_time`` is wall time (time.time) of solve(); on a
    shared 2-core machine wall time is inflated by other jobs, so we also
    record process CPU time (the cython backend without --openmp is
    single-threaded) and the load average, into timing.json.
    """

    def solve(self):
        load0 = os.getloadavg()
        w0, c0 = time.perf_counter(), time.process_time()
        super().solve()
        w1, c1 = time.perf_counter(), time.process_time()
        pa = {p.name: p.get_number_of_particles() for p in self.particles}
        info = dict(
            wall_s=w1 - w0, cpu_s=c1 - c0, loadavg_start=load0,
            loadavg_end=os.getloadavg(), n_particles=pa,
            t_final=float(self.solver.t), n_steps=int(self.solver.count),
            args=sys.argv[1:],
        )
        with open(os.path.join(self.output_dir, 'timing.json'), 'w') as f:
            json.dump(info, f, indent=1)


class DamBreak2DStock(Timed, db.DamBreak2D):
    pass


class DamBreak2DConsistent(Timed, db.DamBreak2D):
    def create_particles(self):
        fluid, boundary = super().create_particles()
        m = self.dx**2 * db.ro
        for pa in (fluid, boundary):
            pa.h[:] = self.h
            pa.m[:] = m
        print("consistent: particle h = %g, m = %g" % (self.h, m))
        return [fluid, boundary]


def main():
    if len(sys.argv) < 2 or sys.argv[1] not in ('stock', 'consistent'):
        sys.exit(__doc__)
    variant = sys.argv.pop(1)
    cls = DamBreak2DStock if variant == 'stock' else DamBreak2DConsistent
    app = cls(fname='dam_break_2d')
    app.run()


if __name__ == '__main__':
    main()

#!/usr/bin/env python
"""Surge front and residual column height from PySPH dam_break_2d output.

Reads PySPH output directories (one run each, as written by run_case.py /
run_pysph.sh), writes one CSV row per output time::

    scheme,dx,n_fluid,T,Z,tau,H

and prints the relative lead of the front against Martin & Moyce (1952).

Definitions (geometry of pysph.examples.dam_break_2d, see RESULTS.md):

* The innermost layer of wall particles sits at x = 0 (left wall) and y = 0
  (floor); the first fluid particles sit one dx inside (x = dx, y = dx).
  The wall *face* is taken half-way between them: x_w = x_wall_row + dx/2,
  y_w = y_floor_row + dx/2 (both measured from the t = 0 file, so = dx/2).
* Front: x_front = max x over all fluid particles.
  Z = (x_front - x_w) / a,  T = t * sqrt(2 g / a),  a = 1 m (nominal column
  width of the example), g = 9.81.
* "Bulk" front (robustness check, pysph_front_bulk.csv): the largest x of a
  fluid particle that has at least NB_MIN = 2 other fluid particles within
  2.5 dx, i.e. ignoring isolated particles/pairs thrown ahead of the surge.
* Residual height: y_top = max y over fluid particles whose x lies within
  2 dx of the left wall face (x < x_w + 2 dx: the first two particle
  columns); H = (y_top - y_w) / (2 a),  tau = t * sqrt(g / a).
"""
import argparse
import csv
import glob
import json
import os
import re
import sys

import numpy as np

G = 9.81
A = 1.0  # nominal column width (m) in pysph.examples.dam_break_2d

# Martin & Moyce (1952), surge front, square-ish column (table from the brief)
MM_T = np.array([0.41, 0.84, 1.19, 1.43, 1.63, 1.83, 1.98, 2.20, 2.32, 2.51,
                 2.65, 2.83, 2.98, 3.11, 3.33])
MM_Z = np.array([1.11, 1.22, 1.44, 1.67, 1.89, 2.11, 2.33, 2.56, 2.78, 3.00,
                 3.22, 3.44, 3.67, 3.89, 4.11])
LEAD_T = (1.0, 1.5, 2.0, 2.5)


# Outputs are cut at the first one whose max fluid speed exceeds 5 sqrt(2 g 2a)
# (31 m/s; free-fall speed from the column top is 6.3 m/s, impact jets at
# the right wall reach ~19 m/s): a numerical
# blow-up, seen only in the dx=0.01 WCSPH run.
VBLOWUP = 5.0 * np.sqrt(2 * G * 2 * A)
NB_MIN, NB_R = 2, 2.5  # bulk front: >= NB_MIN neighbours within NB_R*dx


def bulk_front(x, y, dx, max_tries=2000):
    """Largest x of a particle with >= NB_MIN neighbours within NB_R*dx.

    Returns (x_bulk, number of leading particles skipped)."""
    r2 = (NB_R * dx) ** 2
    order = np.argsort(-x)
    for k, i in enumerate(order[:max_tries]):
        n = np.count_nonzero((x - x[i]) ** 2 + (y - y[i]) ** 2 < r2) - 1
        if n >= NB_MIN:
            return x[i], k
    return float('nan'), max_tries


def output_files(run_dir):
    files = glob.glob(os.path.join(run_dir, '*.npz'))
    files += glob.glob(os.path.join(run_dir, '*.hdf5'))
    files = [f for f in files if re.search(r'_(\d+)\.(npz|hdf5)$', f)]
    return sorted(files, key=lambda f: int(re.search(r'_(\d+)\.', f).group(1)))


def run_meta(run_dir):
    """scheme, dx from timing.json (run_case.py) or the PySPH .info file."""
    args = None
    tj = os.path.join(run_dir, 'timing.json')
    if os.path.exists(tj):
        with open(tj) as f:
            timing = json.load(f)
        args = timing['args']
    else:
        timing = None
        infos = glob.glob(os.path.join(run_dir, '*.info'))
        if infos:
            with open(infos[0]) as f:
                args = json.load(f)['args']
    scheme, dx = 'wcsph', 0.03  # the example's defaults
    if args:
        for i, a in enumerate(args[:-1]):
            if a == '--scheme':
                scheme = args[i + 1]
            elif a == '--dx':
                dx = float(args[i + 1])
    # label: the run directory name before "_dx" (e.g. "sisph-fixdt")
    label = os.path.basename(os.path.normpath(run_dir)).split('_dx')[0]
    return label or scheme, scheme, dx, timing


def analyse(run_dir):
    from pysph.solver.utils import load
    scheme, pysph_scheme, dx, timing = run_meta(run_dir)
    files = output_files(run_dir)
    if not files:
        raise SystemExit('no output files in %s' % run_dir)
    d0 = load(files[0])
    b = d0['arrays']['boundary']
    bx, by = b.get('x'), b.get('y')
    # innermost left-wall row: largest x among wall particles left of the
    # column; innermost floor row: largest y among floor particles.
    x_row = bx[(bx < 0.5) & (by > 0.5)].max()
    y_row = by[(by < 0.5) & (bx > 0.5) & (bx < 3.5)].max()
    x_w, y_w = x_row + dx / 2, y_row + dx / 2
    rows = []
    t_all, xf_all = [], []
    blowup_t = None
    for fn in files:
        d = load(fn)
        t = float(d['solver_data']['t'])
        f = d['arrays']['fluid']
        x, y = f.get('x'), f.get('y')
        vmax = np.sqrt(f.get('u')**2 + f.get('v')**2).max()
        if vmax > VBLOWUP:
            # numerical blow-up: drop this and all later outputs
            blowup_t = t
            break
        x_front = x.max()
        band = x < x_w + 2 * dx
        H = (y[band].max() - y_w) / (2 * A) if band.any() else float('nan')
        xb, nskip = bulk_front(x, y, dx)
        rows.append(dict(scheme=scheme, dx=dx, n_fluid=len(x),
                         T=t * np.sqrt(2 * G / A), Z=(x_front - x_w) / A,
                         tau=t * np.sqrt(G / A), H=H,
                         Z_bulk=(xb - x_w) / A, n_skipped=nskip))
        t_all.append(t)
        xf_all.append(x_front)
    geom = dict(x_row=float(x_row), y_row=float(y_row), x_w=float(x_w),
                y_w=float(y_w), x_right_row=float(bx[(bx > 3.5) & (by > 0.5)].min()),
                fluid_x0=(float(d0['arrays']['fluid'].x.min()),
                          float(d0['arrays']['fluid'].x.max())),
                fluid_y0=(float(d0['arrays']['fluid'].y.min()),
                          float(d0['arrays']['fluid'].y.max())),
                h0=float(d0['arrays']['fluid'].h[0]),
                m0=float(d0['arrays']['fluid'].m[0]),
                n_boundary=int(len(bx)))
    completed = timing is not None
    return dict(scheme=scheme, pysph_scheme=pysph_scheme, dx=dx, rows=rows,
                completed=completed, blowup_t=blowup_t, t_last=t_all[-1], timing=timing, geom=geom,
                t=np.array(t_all), x_front=np.array(xf_all), x_w=x_w)


def lead(T_sim, Z_sim, Tq):
    zs = np.interp(Tq, T_sim, Z_sim, left=np.nan, right=np.nan)
    zm = np.interp(Tq, MM_T, MM_Z)
    return zs, zm, (zs - zm) / zm


def main():
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument('run_dirs', nargs='+')
    p.add_argument('--out', default='pysph_front.csv')
    p.add_argument('--timing-out', default=None,
                   help='also write a per-run timing CSV here')
    opts = p.parse_args()

    results = [analyse(d) for d in opts.run_dirs]

    with open(opts.out, 'w', newline='') as fh:
        w = csv.writer(fh)
        w.writerow(['scheme', 'dx', 'n_fluid', 'T', 'Z', 'tau', 'H'])
        for r in results:
            for row in r['rows']:
                w.writerow([row['scheme'], '%g' % row['dx'], row['n_fluid'],
                            '%.5f' % row['T'], '%.5f' % row['Z'],
                            '%.5f' % row['tau'], '%.5f' % row['H']])
    print('wrote %s' % opts.out)
    bulk_out = os.path.splitext(opts.out)[0] + '_bulk.csv'
    with open(bulk_out, 'w', newline='') as fh:
        w = csv.writer(fh)
        w.writerow(['scheme', 'dx', 'n_fluid', 'T', 'Z_bulk', 'n_skipped'])
        for r in results:
            for row in r['rows']:
                w.writerow([row['scheme'], '%g' % row['dx'], row['n_fluid'],
                            '%.5f' % row['T'], '%.5f' % row['Z_bulk'],
                            row['n_skipped']])
    print('wrote %s' % bulk_out)

    print('\nGeometry read back from the t=0 output files:')
    for r in results:
        g = r['geom']
        print('  %-12s dx=%-5g n_fluid=%d n_boundary=%d h=%.5g m=%.5g '
              'left-wall row x=%.4g floor row y=%.4g right-wall row x=%.4g '
              'fluid x[%.4f,%.4f] y[%.4f,%.4f] wall face x_w=%.4g'
              % (r['scheme'], r['dx'], r['rows'][0]['n_fluid'],
                 g['n_boundary'], g['h0'], g['m0'], g['x_row'], g['y_row'],
                 g['x_right_row'], *g['fluid_x0'], *g['fluid_y0'], g['x_w']))

    for r in results:
        if r['blowup_t'] is not None or not r['completed']:
            print('\nWARNING: %s dx=%g %s; %s; data kept up to t=%.4f s '
                  '(T=%.3f)' % (
                      r['scheme'], r['dx'],
                      'completed' if r['completed'] else
                      'did NOT complete (no timing.json: crashed/killed)',
                      'blow-up (max speed > %.1f m/s) first seen at t=%.4f s'
                      % (VBLOWUP, r['blowup_t']) if r['blowup_t'] is not None
                      else 'no blow-up detected',
                      r['t_last'], r['t_last'] * np.sqrt(2 * G / A)))

    Tq = np.array(LEAD_T)
    print('\nSurge-front lead vs Martin & Moyce (1952), '
          '(Z_sim - Z_MM)/Z_MM, MM interpolated linearly in T')
    print('Z = (max x_fluid - x_w)/a, x_w = dx/2 (wall face), a = 1 m')
    hdr = '%-12s %-5s %-7s' % ('scheme', 'dx', 'n_fluid') + ''.join(
        '   T=%-4.1f Z(lead)   ' % t for t in LEAD_T)
    print(hdr)
    for r in results:
        T = np.array([row['T'] for row in r['rows']])
        Z = np.array([row['Z'] for row in r['rows']])
        zs, zm, ld = lead(T, Z, Tq)
        cells = ''.join('   %5.3f (%+6.1f%%)  ' % (z, 100 * l)
                        for z, l in zip(zs, ld))
        print('%-12s %-5g %-7d%s' % (r['scheme'], r['dx'],
                                    r['rows'][0]['n_fluid'], cells))
    print('Same, with the "bulk" front (isolated leading particles '
          'ignored; max number skipped over the run in brackets):')
    for r in results:
        T = np.array([row['T'] for row in r['rows']])
        Z = np.array([row['Z_bulk'] for row in r['rows']])
        zs, zm, ld = lead(T, Z, Tq)
        nsk = max(row['n_skipped'] for row in r['rows']
                  if row['T'] <= LEAD_T[-1] + 0.1)
        cells = ''.join('   %5.3f (%+6.1f%%)  ' % (z, 100 * l)
                        for z, l in zip(zs, ld))
        print('%-12s %-5g %-7d%s [%d]' % (r['scheme'], r['dx'],
                                         r['rows'][0]['n_fluid'], cells, nsk))
    print('MM Z at these T: ' + '  '.join(
        '%.3f' % z for z in np.interp(Tq, MM_T, MM_Z)))

    TAU_Q = (0.5, 1.0, 1.5, 2.0)
    print('\nResidual column height at the left wall, H = h/(2a), '
          'at tau = t*sqrt(g/a):')
    print('%-12s %-5s ' % ('scheme', 'dx') + ''.join(
        '  tau=%-4.1f' % q for q in TAU_Q))
    for r in results:
        tau = np.array([row['tau'] for row in r['rows']])
        H = np.array([row['H'] for row in r['rows']])
        hq = np.interp(TAU_Q, tau, H, left=np.nan, right=np.nan)
        print('%-12s %-5g ' % (r['scheme'], r['dx']) + ''.join(
            '  %8.3f' % v for v in hq))

    # sensitivity of the lead to the choice of origin / length scale
    print('\nSensitivity of the lead (%) to the front definition:')
    print('  A: origin x=0 (innermost wall-particle row; what the example\'s '
          'own post_process plots)')
    print('  B: origin x_w = dx/2 (wall face; primary, as in the CSV)')
    print('  C: origin x = dx (first fluid column)')
    print('  D: origin x_w, length a_eff = a + dx (PySPH\'s column holds '
          'n = int(a/dx)+1 particles across: its volume is ~a+dx wide), '
          'T and Z both scaled with a_eff')
    print('%-12s %-5s %s' % ('scheme', 'dx', '  '.join(
        'T=%-3.1f A/B/C/D' % t + ' ' * 12 for t in LEAD_T)))
    for r in results:
        t, xf, dx = r['t'], r['x_front'], r['dx']
        cols = []
        for Tqi in LEAD_T:
            vals = []
            for x0, a in ((0.0, A), (r['x_w'], A), (dx, A),
                          (r['x_w'], A + dx)):
                T = t * np.sqrt(2 * G / a)
                Z = (xf - x0) / a
                vals.append(100 * lead(T, Z, Tqi)[2])
            cols.append('/'.join('%+5.1f' % v for v in vals))
        print('%-12s %-5g %s' % (r['scheme'], dx, '  '.join(cols)))

    # timing
    trows = []
    for r in results:
        tm = r['timing']
        if not tm:
            continue
        tf = tm['t_final']
        trows.append(dict(
            scheme=r['scheme'], dx=r['dx'],
            n_fluid=tm['n_particles']['fluid'],
            n_boundary=tm['n_particles']['boundary'],
            n_steps=tm['n_steps'], t_final=tf, mean_dt=tf / tm['n_steps'],
            wall_s=tm['wall_s'], cpu_s=tm['cpu_s'],
            wall_per_sim_s=tm['wall_s'] / tf, cpu_per_sim_s=tm['cpu_s'] / tf,
            load1_start=tm['loadavg_start'][0],
            load1_end=tm['loadavg_end'][0]))
    if trows:
        print('\nSolve time (excludes Cython compile/setup), serial, no '
              'OpenMP:')
        print('%-12s %-5s %7s %6s %7s %7s %9s %9s %9s %11s'
              % ('scheme', 'dx', 'n_fluid', 'n_bnd', 'steps', 'tf',
                 'wall s', 'wall/sim', 'cpu/sim', 'load1 s/e'))
        for q in trows:
            print('%-12s %-5g %7d %6d %7d %7.3f %9.1f %9.1f %9.1f %5.2f/%.2f'
                  % (q['scheme'], q['dx'], q['n_fluid'], q['n_boundary'],
                     q['n_steps'], q['t_final'], q['wall_s'],
                     q['wall_per_sim_s'], q['cpu_per_sim_s'],
                     q['load1_start'], q['load1_end']))
        if opts.timing_out:
            with open(opts.timing_out, 'w', newline='') as fh:
                w = csv.DictWriter(fh, fieldnames=list(trows[0]))
                w.writeheader()
                for q in trows:
                    w.writerow({k: ('%.4g' % v if isinstance(v, float) else v)
                                for k, v in q.items()})
            print('wrote %s' % opts.timing_out)


if __name__ == '__main__':
    sys.exit(main())

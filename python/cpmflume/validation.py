"""Physics oracles for the validation cases (validation.md): hydrostatic pressure, Martin & Moyce
dam break, first-mode sloshing period. Each returns plain numbers that tests and docs quote."""
from __future__ import annotations

from typing import Dict, Sequence

import numpy as np

from .run import Run, Snapshot

# Martin & Moyce (1952), Table 2 (a = 2.25 in), as transcribed in validation.md
MM_FRONT_T = np.array([0.41, 0.84, 1.19, 1.43, 1.63, 1.83, 1.98, 2.20, 2.32, 2.51, 2.65, 2.83, 2.98, 3.11, 3.33])
MM_FRONT_Z = np.array([1.11, 1.22, 1.44, 1.67, 1.89, 2.11, 2.33, 2.56, 2.78, 3.00, 3.22, 3.44, 3.67, 3.89, 4.11])
MM_COLUMN_TAU = np.array([0.56, 0.77, 0.93, 1.08, 1.28, 1.46, 1.66, 1.84, 2.00, 2.21, 2.45, 2.70, 3.06])
MM_COLUMN_H = np.array([0.94, 0.89, 0.83, 0.78, 0.72, 0.67, 0.61, 0.56, 0.50, 0.44, 0.39, 0.33, 0.28])


def hydrostatic_error(snap: Snapshot, rho: float = 1000.0, g: float = 9.81) -> Dict[str, float]:
    """Relative L2 error of p against rho g (h - y), h the mean height of the free-surface fluid.

    Interior fluid particles (not free surface) and, separately, interior fluid plus wet wall particles."""
    fluid = snap.kind == 0
    surface = fluid & (snap.free_surface == 1)
    h = float(np.mean(snap.position[surface, 1]))
    ref = rho * g * (h - snap.position[:, 1])
    inner = fluid & (snap.free_surface == 0)
    wet_wall = (snap.kind == 1) & (snap.free_surface == 0)

    def rel(mask):
        return float(np.sqrt(np.sum((snap.pressure[mask] - ref[mask]) ** 2) / np.sum(ref[mask] ** 2)))

    speed = np.hypot(snap.velocity[fluid, 0], snap.velocity[fluid, 1])
    return {
        "surface_level": h,
        "error_interior": rel(inner),
        "error_with_walls": rel(inner | wet_wall),
        "max_speed": float(speed.max()),
        "interior_flagged_surface": int(np.sum(surface & (snap.position[:, 1] < h - 1.5 * _spacing(snap)))),
    }


def _spacing(snap: Snapshot) -> float:
    w = snap.position[snap.kind == 1]
    d = np.hypot(*(w[1:] - w[:-1]).T)
    return float(np.median(d))


def dam_break_front(run: Run, a: float, g: float = 9.81, probe: str = "front.x",
                    at: Sequence[float] = (1.0, 1.5, 2.0, 2.5)) -> Dict[str, float]:
    """Relative lead of the surge front over Martin & Moyce, (Z - Z_MM) / Z_MM, at the given T."""
    t = run.series["t"]
    T = t * np.sqrt(2 * g / a)
    Z = run.series[probe] / a
    out = {}
    for Tq in at:
        if Tq > T.max():
            continue
        out["lead_T%.1f" % Tq] = float((np.interp(Tq, T, Z) - np.interp(Tq, MM_FRONT_T, MM_FRONT_Z)) / np.interp(Tq, MM_FRONT_T, MM_FRONT_Z))
    return out


def front_at(run: Run, a: float, T_values: Sequence[float], g: float = 9.81, probe: str = "front.x") -> np.ndarray:
    """Z = x_front / a interpolated at the given T = t sqrt(2 g / a)."""
    t = run.series["t"]
    return np.interp(np.asarray(T_values), t * np.sqrt(2 * g / a), run.series[probe] / a)


def column_height(run: Run, a: float, g: float = 9.81, probe: str = "column.h",
                  at: Sequence[float] = (1.0, 1.5, 2.0)) -> Dict[str, float]:
    """Relative error of the residual column height H = h / 2a against MM at tau = t sqrt(g / a)."""
    tau = run.series["t"] * np.sqrt(g / a)
    H = run.series[probe] / (2 * a)
    return {"column_err_tau%.1f" % q: float((np.interp(q, tau, H) - np.interp(q, MM_COLUMN_TAU, MM_COLUMN_H)) / np.interp(q, MM_COLUMN_TAU, MM_COLUMN_H))
            for q in at if q <= tau.max()}


def sloshing_theory(length: float, depth: float, g: float = 9.81) -> float:
    """First-mode period of a standing wave: omega^2 = g k tanh(k h), k = pi / L."""
    k = np.pi / length
    return float(2 * np.pi / np.sqrt(g * k * np.tanh(k * depth)))


def sloshing_period(run: Run, probe: str, mean_level: float) -> Dict[str, float]:
    """Period from the up- and down-crossings of (eta - mean) of a standing-wave series (a wall
    gauge, or better a ``surface_mode`` probe's ``.amplitude`` with mean 0), and the amplitude
    decay per period from a least-squares line through the logarithms of all its crests (one per
    half period between crossings, parabola-refined): every crest counts, so one noisy crest
    moves it less than it moves a ratio of two."""
    t = run.series["t"]
    eta = run.series[probe] - mean_level
    s = np.sign(eta)
    idx = np.nonzero(s[1:] * s[:-1] < 0)[0]
    crossings = t[idx] - eta[idx] * (t[idx + 1] - t[idx]) / (eta[idx + 1] - eta[idx])
    if len(crossings) < 3:
        return {"period": float("nan"), "crossings": float(len(crossings))}
    half = np.diff(crossings)
    period = 2 * float(np.median(half))
    tc, crests = [], []
    for a, b in zip(idx[:-1], idx[1:]):
        k = a + 1 + int(np.argmax(np.abs(eta[a + 1:b + 1])))
        shift, top = 0.0, eta[k]
        if 0 < k < len(eta) - 1:
            denom = eta[k - 1] - 2 * eta[k] + eta[k + 1]
            if denom != 0:
                shift = float(np.clip(0.5 * (eta[k - 1] - eta[k + 1]) / denom, -0.5, 0.5))
                top = eta[k] - 0.25 * (eta[k - 1] - eta[k + 1]) * shift
        tc.append(t[k] + shift * (t[min(k + 1, len(t) - 1)] - t[k]))
        crests.append(abs(float(top)))
    decay = float("nan")
    if len(crests) >= 3 and min(crests) > 0:
        rate = float(np.polyfit(tc, np.log(crests), 1)[0])  # 1/s, of the amplitude
        decay = float(1 - np.exp(rate * period))
    return {"period": period, "crossings": float(len(crossings)), "decay_per_period": decay, "crests": float(len(crests)),
            "first_crest": crests[0] if crests else float("nan")}


def period_from_energy(run: Run, column: str = "energy.ke") -> Dict[str, float]:
    """Standing-wave period from the kinetic energy, which peaks twice per period: twice the mean
    spacing of its local minima (parabola-refined), and the decay of its maxima per period."""
    t, e = run.series["t"], run.series[column]
    mins, maxs = [], []
    for k in range(1, len(e) - 1):
        for store, sign in ((mins, 1.0), (maxs, -1.0)):
            if sign * e[k] < sign * e[k - 1] and sign * e[k] <= sign * e[k + 1]:
                denom = e[k - 1] - 2 * e[k] + e[k + 1]
                shift = 0.5 * (e[k - 1] - e[k + 1]) / denom if denom != 0 else 0.0
                store.append((t[k] + shift * (t[k + 1] - t[k]), e[k]))
    # keep only the deep minima and the high maxima (the sloshing beats, not sampling noise)
    emax = float(np.max(e))
    mins = [m for m in mins if m[1] < 0.2 * emax]
    maxs = [m for m in maxs if m[1] > 0.5 * emax]
    # particle-scale wiggles can split one minimum into two a few samples apart: keep the deeper
    # of any pair closer than a quarter of the typical spacing
    if len(mins) >= 3:
        typical = float(np.median(np.diff([m[0] for m in mins])))
        merged = [mins[0]]
        for m in mins[1:]:
            if m[0] - merged[-1][0] < 0.25 * typical:
                merged[-1] = min(merged[-1], m, key=lambda q: q[1])
            else:
                merged.append(m)
        mins = merged
    if len(mins) < 2:
        return {"period": float("nan"), "minima": float(len(mins))}
    tm = np.array([m[0] for m in mins])
    period = 2 * float((tm[-1] - tm[0]) / (len(tm) - 1))
    decay = float("nan")
    if len(maxs) >= 3:
        peaks = np.array([m[1] for m in maxs])
        # KE ~ amplitude^2 and peaks twice per period: amplitude decay per period = 1 - (E_{k+2}/E_k)^(1/2)
        decay = float(1 - np.median(np.sqrt(peaks[2:] / peaks[:-2])))
    return {"period": period, "minima": float(len(mins)), "decay_per_period": decay}


class SurfaceWaves:
    """Linear water waves of a tank whose free surface starts perturbed and whose water starts at
    rest: what the Navier-Stokes equations give for the jittered tank's own initial surface.

    The top row's heights about their mean, taken on the lattice's abscissae (a DCT-II, so that
    the modes' energies add up to the surface's potential energy), are the amplitudes a_n of the
    tank's modes cos(n pi x / L); each oscillates at w_n^2 = g k_n tanh(k_n h) and loses its
    energy at 4 nu k_n^2 (a free surface's viscous damping, Lamb section 348). The kinetic energy
    is sum_n (rho g a_n^2 L / 4) sin^2(w_n t) exp(-4 nu k_n^2 t), and the surface velocity
    u = -a w coth(k h) sin(k x) sin(w t), v = a w cos(k x) sin(w t) summed over the modes."""

    def __init__(self, snap: Snapshot, l0: float, length: float, depth: float, rho: float = 1000.0, g: float = 9.81, nu: float = 1e-6):
        fluid = snap.kind == 0
        x, y = snap.position[fluid, 0], snap.position[fluid, 1]
        top = y > y.max() - 0.5 * l0
        eta = (y[top] - y[top].mean())[np.argsort(x[top])]
        n = len(eta)
        self.x = (np.arange(n) + 0.5) * length / n
        basis = np.cos(np.outer(self.x, np.arange(n)) * np.pi / length)
        a = np.linalg.solve(basis, eta)
        self.a = a[1:]
        self.k = np.arange(1, n) * np.pi / length
        self.w = np.sqrt(g * self.k * np.tanh(self.k * depth))
        self.coth = 1.0 / np.tanh(self.k * depth)
        self.nu, self.rho, self.g, self.length, self.h = nu, rho, g, length, depth
        self.potential_energy = 0.5 * rho * g * float(np.sum(eta ** 2)) * length / n

    def _decay(self, t: float) -> np.ndarray:
        return np.exp(-2 * self.nu * self.k ** 2 * t)  # of the amplitude

    def kinetic_energy(self, t: float) -> float:
        return float(np.sum(0.25 * self.rho * self.g * self.a ** 2 * self.length * (np.sin(self.w * t) * self._decay(t)) ** 2))

    def surface_speeds(self, t: float, layer: float = 0.0) -> np.ndarray:
        """The speed at the lattice's abscissae at the surface (layer 0), or averaged over the top
        `layer` of water (the top row's l0: what a particle of that row, which stands for the
        water of its cell, moves at; the short modes' motion fades within 1 / k of the surface)."""
        s = self.a * self.w * np.sin(self.w * t) * self._decay(t)
        fu, fv = self.coth, np.ones_like(self.k)
        if layer > 0:
            # the depth profiles cosh(k (y + h)) / sinh(k h) of u and sinh(k (y + h)) / sinh(k h)
            # of v, averaged over -layer < y < 0
            # (ratios of sinh and cosh written with decaying exponentials: k h reaches the
            # hundreds at the particle scale)
            kh, kl = self.k * self.h, self.k * layer
            below = np.exp(-kl) / (1 - np.exp(-2 * kh))  # e^(b - a) / (1 - e^(-2a)), a = k h, b = k (h - layer)
            fu = (1 - below * (1 - np.exp(-2 * (kh - kl)))) / kl
            fv = (self.coth - below * (1 + np.exp(-2 * (kh - kl)))) / kl
        u = -(np.sin(np.outer(self.x, self.k)) * (s * fu)).sum(axis=1)
        v = (np.cos(np.outer(self.x, self.k)) * (s * fv)).sum(axis=1)
        return np.hypot(u, v)

    def mean_kinetic_energy(self, t0: float, t1: float, samples: int = 400) -> float:
        return float(np.mean([self.kinetic_energy(t) for t in np.linspace(t0, t1, samples)]))

"""V2: Floquet response (Eqs. 15-17) of the 4-DOF torsional gear pair vs direct integration.

The system of the paper's Fig. 5: motor, gear 1, gear 2 and load on torsional springs
(the testbed's coupling + input-shaft and output couplings), gears 1-2 meshing with a
rectangular stiffness wave (two/one tooth pairs, contact ratio 1.6) whose period is the
mesh period at 2100 rpm, plus coupling and mesh damping; the motor torque balances the
load torque.  Two starts as in Figs. 6-7: from standstill (the load applied at t = 0) and
with the whole train turning at 2100 rpm from the mean static deflection.  The Floquet
response is the product of transition matrices (``floquet.floquet_response``); the
reference integrates each
constant-stiffness interval with ``solve_ivp`` (DOP853, rtol 1e-12) restarted at every
stiffness switch.  Errors of theta_4 and omega_4 are relative to their peak values; for
the running start the vibration (the deviation from the rigid rotation, which lies in
the null space of K and C and so obeys the same equations) is also compared on its own,
relative to its peak, so that round-off of the large rotation cannot hide a wrong
vibration.

Criteria from the reference integration's error: DOP853 with local tolerance rtol = 1e-12,
restarted at each of the 2 stiffness switches per period, accumulates at most about
rtol per restart, so the response must agree to ``2.5 rtol n_restarts`` of its peak (1e-9
over 200 periods).  The vibration of the running start is compared relative to its own
(smaller) peak: the bound is amplified by peak(theta_4) / peak(vibration).
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

from floquet import PeriodicSystem
from floquet.response import floquet_response
from models.gears.derived import gear_mass, mesh_mean_stiffness, torsion_springs
from models.gears.mesh_stiffness import RectangularStiffness
from validation.figures import pyplot, save
from validation.suite.cases.base import CaseResult, check_max

TITLE = "V2 Floquet response of the 4-DOF gear pair vs direct integration"
SPEED_RPM = 2100.0
CONTACT_RATIO = 1.6


def gear_pair_system(gb):
    """(PeriodicSystem.piecewise, forcing (4,), rigid-rotation direction (4,), info)."""
    m0 = gb.meshes[0]
    g1, g2 = gb.gear(m0.driver), gb.gear(m0.driven)
    r1, r2 = g1.base_radius_value, g2.base_radius_value
    springs = {(s.a, s.b): s for s in torsion_springs(gb)}
    kin = springs[("motor", g1.name)]
    I = np.array([gb.motor.inertia, gear_mass(gb, g1.name).polar_inertia,
                  gear_mass(gb, g2.name).polar_inertia, gb.load.inertia])
    k3, c3 = gb.load.coupling_stiffness, gb.load.coupling_damping
    kmean = mesh_mean_stiffness(gb, 0)
    rect = RectangularStiffness.from_contact_ratio(kmean, CONTACT_RATIO)
    w = np.array([0.0, r1, -r2, 0.0])
    Kb = np.zeros((4, 4))
    Cb = np.zeros((4, 4))
    for (a, b), k, c in (((0, 1), kin.stiffness, kin.damping), ((2, 3), k3, c3)):
        for mat, v in ((Kb, k), (Cb, c)):
            mat[a, a] += v
            mat[b, b] += v
            mat[a, b] -= v
            mat[b, a] -= v
    me = 1 / (r1**2 / I[1] + r2**2 / I[2])
    cm = 2 * 0.02 * np.sqrt(kmean * me)
    C = Cb + cm * np.outer(w, w)
    f_mesh = g1.teeth * SPEED_RPM / 60.0
    T = 1.0 / f_mesh
    lo, hi = rect.switch_phases()  # high on [0, lo) U [hi, 1)
    K_hi = Kb + rect.high * np.outer(w, w)
    K_lo = Kb + rect.low * np.outer(w, w)
    pieces = [K_hi, K_lo, K_hi]
    durations = [lo * T, (hi - lo) * T, (1 - hi) * T]
    system = PeriodicSystem.piecewise(np.diag(I), C, pieces, durations)
    TL = 20.0
    force = np.array([TL * r1 / r2, 0.0, 0.0, -TL])
    rigid = np.array([1.0, 1.0, r1 / r2, r1 / r2])
    return system, force, rigid, {"mesh_frequency_hz": f_mesh, "k_low": rect.low,
                                  "k_high": rect.high, "load_torque": TL}


def direct_integration(system: PeriodicSystem, force, x0, v0, t):
    """Reference: DOP853 (rtol 1e-12) restarted on each constant-stiffness interval."""
    n = system.n
    Minv = np.linalg.inv(system.M)
    C = system.pieces[0].C
    T = system.period
    edges = np.cumsum([0.0] + [p.duration for p in system.pieces])
    n_periods = int(np.ceil((t[-1] - t[0]) / T)) + 1
    cuts = {t[0] + j * T + e for j in range(n_periods) for e in edges[:-1]}
    bounds = sorted(b for b in cuts | {t[-1]} if t[0] <= b <= t[-1])
    y = np.concatenate([x0, v0])
    out = np.empty((t.size, 2 * n))
    out[0] = y
    g = np.concatenate([np.zeros(n), Minv @ force])
    for a, b in zip(bounds[:-1], bounds[1:], strict=True):
        i = int(np.searchsorted(edges, ((a + b) / 2 - t[0]) % T, side="right") - 1)
        A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ system.pieces[i].K, -Minv @ C]])
        sel = np.flatnonzero((t > a) & (t <= b))
        t_eval = np.unique(np.append(t[sel], b))
        sol = solve_ivp(lambda _t, yy, A=A: A @ yy + g, (a, b), y, method="DOP853",
                        rtol=1e-12, atol=1e-15, t_eval=t_eval)
        if not sol.success:
            raise RuntimeError(f"reference integration failed: {sol.message}")
        out[sel] = sol.y.T[: sel.size]
        y = sol.y[:, -1]
    return out[:, :n], out[:, n:]


def run(gb, quick: bool = False, out: Path | None = None, reference_gearbox=None) -> CaseResult:
    """Run V2.  The direct integration uses the gear pair of ``reference_gearbox``
    (default ``gb``): a deliberately different one makes the checks fail."""
    t0 = time.perf_counter()
    system, force, rigid, info = gear_pair_system(gb)
    ref_system = system if reference_gearbox is None else gear_pair_system(reference_gearbox)[0]
    n_periods = 40 if quick else 200
    t = np.linspace(0.0, n_periods * system.period, 20 * n_periods + 1)
    cases = {"standstill": 0.0, f"{SPEED_RPM:g} rpm": SPEED_RPM * 2 * np.pi / 60}
    checks, curves = [], {}
    # static deflection under the load at mean stiffness (motor angle held at 0)
    Kmean = sum(p.K * p.duration for p in system.pieces) / system.period
    x_static = np.zeros(4)
    x_static[1:] = np.linalg.solve(Kmean[1:, 1:], force[1:])
    rtol = 1e-12
    n_restarts = 2 * n_periods
    limit = 2.5 * rtol * n_restarts
    for label, omega in cases.items():
        # standstill: at rest, the load applied at t = 0 (Fig. 6); running: the train
        # turning at 2100 rpm from the mean static deflection, so what remains is the
        # parametric response to the mesh stiffness switching (Fig. 7)
        x0 = np.zeros(4) if omega == 0 else x_static
        v0 = omega * rigid
        fr = floquet_response(system, x0, v0, t, forcing=force)
        xr, vr = direct_integration(ref_system, force, x0, v0, t)
        xf, vf = fr.x.T, fr.v.T
        # the signals as the paper plots them: errors relative to their peak
        sx = np.abs(xf[:, 3] - xr[:, 3]) / np.abs(xr[:, 3]).max()
        sv = np.abs(vf[:, 3] - vr[:, 3]) / np.abs(vr[:, 3]).max()
        key = label.replace(" ", "_")
        checks.append(check_max(
            f"response_{key}", np.concatenate([sx, sv]), limit,
            "max |Floquet - integration| of theta_4 and omega_4 / their peak values "
            f"(2.5 x rtol x {n_restarts} restarts of the reference integration)",
            {"theta4_max_rel_error": float(sx.max()), "omega4_max_rel_error": float(sv.max()),
             "n_expm": int(fr.get("n_expm", 0)), "periods": n_periods}))
        # the vibration itself: the rigid rotation is in the null space of K and C, so the
        # deviation from it obeys the same equations from (x0, v0 - omega r); solving for it
        # directly keeps round-off of the large rotation out of the comparison
        fz = floquet_response(system, x0, v0 - omega * rigid, t, forcing=force)
        xz, vz = direct_integration(ref_system, force, x0, v0 - omega * rigid, t)
        vib_x, vib_v = xz - x0, vz
        ex = np.abs(fz.x.T[:, 3] - xz[:, 3]) / np.abs(vib_x[:, 3]).max()
        ev = np.abs(fz.v.T[:, 3] - vz[:, 3]) / np.abs(vib_v[:, 3]).max()
        curves[label] = (t, vib_x[:, 3], fz.x.T[:, 3] - x0[3], vib_v[:, 3], fz.v.T[:, 3], ex, ev)
        if omega:
            amp = max(np.abs(xz[:, 3]).max() / np.abs(vib_x[:, 3]).max(),
                      np.abs(vz[:, 3]).max() / np.abs(vib_v[:, 3]).max())
            checks.append(check_max(
                f"vibration_{key}", np.concatenate([ex, ev]), limit * amp,
                "max |Floquet - integration| of the vibration of theta_4 and omega_4 "
                "(deviation from the rigid rotation) / its peak (the response's bound x "
                "peak of the integrated state / peak of the vibration)",
                {"theta4_max_rel_error": float(ex.max()),
                 "omega4_max_rel_error": float(ev.max()), "amplification": float(amp)}))
    figs = ()
    if out is not None:
        figs = (_figure(Path(out), curves, info),)
        checks = [type(c)(c.name, c.passed, c.criterion, c.values, figs) for c in checks]
    return CaseResult("V2", TITLE, tuple(checks), figs, notes=__doc__.split("\n", 1)[1].strip(),
                      wall_time_s=time.perf_counter() - t0)


def _figure(out: Path, curves, info) -> str:
    plt = pyplot()

    fig, axes = plt.subplots(3, len(curves), figsize=(10, 7), sharex="col", squeeze=False)
    for j, (label, (t, xr, xf, vr, vf, ex, ev)) in enumerate(curves.items()):
        ms = t * 1e3
        ax = axes[0, j]
        ax.plot(ms, xr * 1e6, "k-", lw=1.2, label="direct integration")
        ax.plot(ms, xf * 1e6, "C1--", lw=0.9, label="Floquet (transition matrices)")
        ax.set_ylabel(r"$\theta_4$ vibration ($\mu$rad)")
        ax.set_title(f"start: {label}", fontsize=9)
        ax.legend(fontsize=7)
        ax = axes[1, j]
        ax.plot(ms, vr, "k-", lw=1.2)
        ax.plot(ms, vf, "C1--", lw=0.9)
        ax.set_ylabel(r"$\omega_4$ vibration (rad/s)")
        ax = axes[2, j]
        ax.semilogy(ms, np.maximum(ex, 1e-17), lw=0.8, label=r"Error($\theta_4$)")
        ax.semilogy(ms, np.maximum(ev, 1e-17), lw=0.8, label=r"Error($\omega_4$)")
        ax.set_ylabel("error / peak vibration")
        ax.set_xlabel("time (ms)")
        ax.legend(fontsize=7)
    fig.suptitle(f"4-DOF gear pair, rectangular mesh stiffness {info['k_low']:.3g}/"
                 f"{info['k_high']:.3g} N/m at {info['mesh_frequency_hz']:.0f} Hz", fontsize=9)
    return save(fig, out / "v2_floquet_response.png")

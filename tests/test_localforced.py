"""The periodic steady state of a locally perturbed system (floquet.longperiod.localforced) against
independent references.

References: (a) the periodic boundary value solved by DOP853 shooting -- the augmented
propagator ``[Phi, g]`` integrated knot interval by knot interval in time order on the
exact coefficients (``LocallyPerturbedSystem.stiffness_at``, the forcing interpolated
independently): another integrator, no repetition, no collocation, no shared products;
(b) constant coefficients: the static solution ``K^-1 f`` (closed form); (c) the faulted
testbed against the low-rank harmonic balance of validation.spectrum.faulted (frequency
domain, the stiffness as its Fourier series: independent of the knot maps except for the
model matrices).  Negative controls: a forcing one knot late, half the crack.
"""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from floquet import PeriodicSystem
from floquet.errors import ShapeError
from floquet.longperiod.localfault import LocallyPerturbedSystem
from floquet.longperiod.localforced import local_periodic_response

REPEATS, NB = 3, 12


def _chain(shift=0):
    """3-DOF chain grounded at DOF 0 (spring k1 periodic in the base period), a local
    piecewise-linear change of spring 2 in base period 1, a load and a local forcing."""
    M = np.diag([1.0, 2.0, 1.5])
    e = np.eye(3)
    w1, w2, w3 = e[0], e[0] - e[1], e[1] - e[2]
    K0 = 30 * np.outer(w1, w1) + 20 * np.outer(w2, w2) + 12 * np.outer(w3, w3)
    C = 0.01 * K0 + 0.05 * M
    Tb = 2.0
    base = PeriodicSystem.from_harmonics(M, C, {0: K0, 1: (3 - 2j) * np.outer(w1, w1)}, Tb)
    N = REPEATS * NB
    d = np.zeros((1, N))
    d[0, 14:19] = [6.0, 9.0, 4.0, -2.0, 3.0]
    sysm = LocallyPerturbedSystem(base, REPEATS, w2[None, :], d)
    load = np.array([1.0, 0.0, -0.5])
    F = np.array([[0.0, 2.0, 1.0]])
    beta = np.zeros((1, N))
    beta[0, (np.array([4, 5, 27]) + shift) % N] = [1.0, -0.5, 0.7]
    return sysm, load, F, beta


def _shooting(sysm, load, F, beta, factors=None, mid=False):
    """x(t_k), x'(t_k) (N, 2n) of the periodic solution by DOP853 shooting (the forcing
    amplitude ``beta``, times ``factors`` if given, each linear between the knots); with
    ``mid`` at the interval midpoints instead."""
    n, N = sysm.n, sysm.knots
    M = np.asarray(sysm.base.M)
    C = np.asarray(sysm.base.C_harmonic(0).real)
    Mi = np.linalg.inv(M)
    h = sysm.period / N

    def rhs_on(k):
        def rhs(t, y):
            K = sysm.stiffness_at(t)
            s = (t - k * h) / h
            b = beta[:, k] * (1 - s) + beta[:, (k + 1) % N] * s
            if factors is not None:
                b = b * (factors[:, k] * (1 - s) + factors[:, (k + 1) % N] * s)
            A = np.zeros((2 * n + 1, 2 * n + 1))
            A[:n, n:2 * n] = np.eye(n)
            A[n:2 * n, :n] = -Mi @ K
            A[n:2 * n, n:2 * n] = -Mi @ C
            A[n:2 * n, 2 * n] = Mi @ (load + b @ F)
            return (A @ y.reshape(2 * n + 1, -1)).ravel()
        return rhs

    P = np.eye(2 * n + 1)
    parts, mids = [], []
    for k in range(N):
        parts.append(P)
        sol = solve_ivp(rhs_on(k), (k * h, (k + 1) * h), P.ravel(), method="DOP853",
                        t_eval=[(k + 0.5) * h, (k + 1) * h], rtol=1e-13, atol=1e-15)
        mids.append(sol.y[:, 0].reshape(2 * n + 1, 2 * n + 1))
        P = sol.y[:, -1].reshape(2 * n + 1, 2 * n + 1)
    m = 2 * n
    y0 = np.append(np.linalg.solve(np.eye(m) - P[:m, :m], P[:m, m]), 1.0)
    if mid:
        return np.array([Pk @ y0 for Pk in mids])[:, :m]
    return np.array([Pk @ y0 for Pk in parts])[:, :m]


@pytest.fixture(scope="module")
def reference():
    sysm, load, F, beta = _chain()
    return _shooting(sysm, load, F, beta)


def _harmonic_error(y, ref):
    Y, R = np.fft.rfft(y, axis=0), np.fft.rfft(ref, axis=0)
    return float((np.abs(Y[1:] - R[1:]).max(axis=0) / np.abs(R[1:]).max(axis=0)).max())


def test_matches_dop853_shooting_and_the_estimate_bounds_the_coarse_error(reference):
    sysm, load, F, beta = _chain()
    r = local_periodic_response(sysm, load, forcing_vectors=F, forcing_values=beta, nodes=3,
                                max_harmonic=NB)
    # Q + 2 = 5 nodes, order 10, h |lambda| ~ 1: measured 5e-10 of the largest value
    assert np.abs(r.y - reference).max() <= 1e-8 * np.abs(reference).max()
    mid = _shooting(sysm, load, F, beta, mid=True)  # the half-interval maps
    assert np.abs(r.mid - mid).max() <= 1e-8 * np.abs(mid).max()
    assert r.info["closure"] < 1e-12  # one long period of the maps returns to y(0)
    assert r.info["base_period_kinds"] == 3 and r.info["intervals"] < sysm.knots
    # the Q vs Q + 2 estimate is the size of the Q-node error (measured 6e-6 and 1.1e-5)
    err_c = _harmonic_error(r.coarse, reference)
    assert 0.2 * r.error_estimate <= err_c <= 2 * r.error_estimate
    assert _harmonic_error(r.y, reference) <= 1e-3 * r.error_estimate
    assert not r.success  # the default tol 1e-6 is not met by the Q = 3 estimate here
    # more nodes: converged
    r7 = local_periodic_response(sysm, load, forcing_vectors=F, forcing_values=beta,
                                 nodes=5, tol=1e-6, max_harmonic=NB // 4)
    assert r7.error_estimate < 1e-6
    assert np.abs(r7.y - reference).max() <= 1e-9 * np.abs(reference).max()


def test_forcing_one_knot_late_fails(reference):
    sysm, load, F, beta = _chain(shift=1)
    r = local_periodic_response(sysm, load, forcing_vectors=F, forcing_values=beta, nodes=3)
    assert np.abs(r.y - reference).max() > 1e-2 * np.abs(reference).max()


def test_constant_coefficients_give_the_static_solution():
    sysm, load, _, _ = _chain()
    K0 = np.asarray(sysm.base.K_harmonic(0).real)
    flat = LocallyPerturbedSystem(
        PeriodicSystem.from_harmonics(sysm.base.M, sysm.base.C_harmonic(0).real, {0: K0},
                                      sysm.base.period), REPEATS, sysm.vectors,
        np.zeros_like(sysm.values))
    r = local_periodic_response(flat, load)
    x = np.linalg.solve(K0, load)
    assert np.abs(r.y[:, :3] - x).max() <= 1e-12 * np.abs(x).max()
    assert np.abs(r.y[:, 3:]).max() <= 1e-12 * np.abs(x).max() * 2 * np.pi / sysm.period
    # displacements only: the velocities are zero (round-off harmonics, no relative scale)
    r = local_periodic_response(flat, load, rows=np.eye(3, 6))
    assert r.success and r.error_estimate <= 1e-7 and r.aliasing_estimate <= 1e-7


def test_bad_input_is_one_clear_error():
    sysm, load, F, beta = _chain()
    with pytest.raises(ShapeError, match="load"):
        local_periodic_response(sysm, load[:2])
    with pytest.raises(ShapeError, match="forcing_values"):
        local_periodic_response(sysm, load, forcing_vectors=F, forcing_values=beta[:, :5])
    with pytest.raises(ValueError, match="give both"):
        local_periodic_response(sysm, load, forcing_vectors=F)
    with pytest.raises(ValueError, match="nodes"):
        local_periodic_response(sysm, load, nodes=1)
    with pytest.raises(ShapeError, match="rows"):
        local_periodic_response(sysm, load, rows=np.eye(3))
    # a free body (no ground spring): the load would accelerate it
    e = np.eye(2)
    w = e[0] - e[1]
    free = PeriodicSystem.from_harmonics(np.eye(2), 0.1 * np.outer(w, w),
                                         {0: np.outer(w, w)}, 1.0)
    with pytest.raises(ValueError, match="rigid-body"):
        local_periodic_response(LocallyPerturbedSystem(free, 1, w[None], np.zeros((1, 4))),
                                np.array([1.0, -1.0]))


# --- the faulted testbed: the knot route (validation.spectrum.faulted_knots) vs the harmonic
# balance

BASIS = "modes"  # 23 DOF, as the other faulted-spectrum tests
SENSORS = ["stage1.deflection", "intermediate-a.housing_acceleration_z"]


def _crack(depth, gear="gear1", drive="speed", pem=False, rpm=1710.0):
    from models import testbed
    from models.description.gearbox import gearbox_from_dict, gearbox_to_dict, with_value
    from validation.faults.steady import diagnosis_gearbox

    base = with_value(testbed(), "motor.drive", drive)
    fault = [dict(gear=gear, type="crack", tooth=0, depth=depth)]
    if pem:  # V6's description: the potential-energy stiffness on every mesh
        return diagnosis_gearbox(base, fault, speed_rpm=rpm)
    d = gearbox_to_dict(with_value(base, "operating.speed_rpm", rpm))
    d["faults"] = fault
    return gearbox_from_dict(d)


def _knots(gb, rpm, fmax):
    from models.sensors import HOUSING_MASS_KG, resolve
    from validation.spectrum.faulted import faulted_spectrum

    return faulted_spectrum(gb, resolve(gb, SENSORS), rpm, fmax, basis=BASIS,
                            housing_mass_kg=HOUSING_MASS_KG, route="knots")


def _line_difference(a_res, b_res):
    """Largest line difference per sensor relative to ``a_res``'s strongest line (lines
    left out below min_relative count as 0)."""
    out = {}
    for nm, s in a_res.sensors.items():
        a = {ln.harmonic: ln.amplitude for ln in s.lines}
        b = {ln.harmonic: ln.amplitude for ln in b_res.sensors[nm].lines}
        out[nm] = max(abs(a.get(k, 0.0) - b.get(k, 0.0)) for k in set(a) | set(b)) / max(
            a.values())
    return out


@pytest.mark.slow  # ~6 s
@pytest.mark.parametrize("drive", ["speed", "torque"])
def test_faulted_testbed_lines_match_the_harmonic_balance_and_half_the_crack_fails(drive):
    """1 mm crack on gear 1, 1710 rpm, lines to 3 kHz: the knot route (the faulted
    revolution table exact on its samples, the healthy stage 2 as its series) against the
    harmonic balance (the table's Fourier series to 20 kHz): within the sum of the two
    estimates (measured 2.1e-7 / 7.5e-8 against 3.2e-8 + 1.0e-6 for the speed drive: the
    harmonic balance's own error at 20 kHz, 2.5e-7 by its docstring).  A
    torque-driven motor: both solve M-orthogonal to the free rotation.  Half the crack is
    off by far more (measured 1.8e-2 / 6.6e-3).  (A crack on another tooth of the same gear
    is no control: the line amplitudes are invariant under that time shift.)"""
    from validation.spectrum.healthy import predict_spectrum

    gb = _crack(1e-3, drive=drive)
    kn = _knots(gb, 1710.0, 3000.0)
    hb = predict_spectrum(gb, SENSORS, basis=BASIS, fmax_hz=3000.0,
                          fault_route="harmonic-balance")
    assert kn.success and hb.success, (kn.message, hb.message)
    assert kn.details["route"] == "faulted knot-interval steady state"
    assert kn.fundamental_hz == pytest.approx(hb.fundamental_hz, rel=1e-12)
    est = {nm: kn.details["truncation_estimate"][nm] + hb.details["truncation_estimate"][nm]
           for nm in SENSORS}
    diff = _line_difference(hb, kn)
    for nm in SENSORS:
        assert diff[nm] <= est[nm], (nm, diff[nm], est[nm])
        assert {ln.harmonic: ln.origin for ln in kn.sensors[nm].lines[:20]} == \
            {ln.harmonic: ln.origin for ln in hb.sensors[nm].lines[:20]}
    if drive == "speed":
        bad = _line_difference(hb, _knots(_crack(0.5e-3), 1710.0, 3000.0))
        assert all(bad[nm] > 100 * est[nm] for nm in SENSORS), (bad, est)


@pytest.mark.slow  # ~6 s
def test_potential_energy_stiffness_at_2280_rpm_meets_the_tolerance():
    """V6's description (potential-energy stiffness with its steps on both meshes), 1.5 mm
    crack on gear 3, 2280 rpm, 5 kHz band: the harmonic balance stops at its 160 kHz cap
    with an estimate of 2.2e-5 (not a success); the knot route keeps the stiffness exact
    and meets 1e-5 (estimate 1.6e-9 / 1.6e-10, from the aliasing of the samples;
    collocation 1e-12).  Reference: the harmonic balance at 320 kHz (estimate 5.7e-7 /
    6.3e-8): the knot lines within the sum of the estimates (measured 8.8e-9 / 9.9e-10);
    the capped 160 kHz lines within their own estimate of the knot ones (5.6e-7).  Half
    the crack is off by far more."""
    from validation.spectrum.healthy import predict_spectrum

    gb = _crack(1.5e-3, gear="gear3", pem=True, rpm=2280.0)
    kn = _knots(gb, 2280.0, 5000.0)
    capped = predict_spectrum(gb, SENSORS, basis=BASIS, fault_route="harmonic-balance")
    ref = predict_spectrum(gb, SENSORS, basis=BASIS, fault_max_frequency_hz=320e3,
                           fault_route="harmonic-balance")
    assert kn.success, kn.message
    assert not capped.success and "above tol" in capped.message
    est = kn.details["truncation_estimate"]
    assert max(est.values()) <= 1e-5
    assert max(kn.details["collocation_estimate"].values()) < 1e-9
    diff = _line_difference(ref, kn)
    off = _line_difference(capped, kn)
    for nm in SENSORS:
        assert diff[nm] <= est[nm] + ref.details["truncation_estimate"][nm], (nm, diff[nm])
        assert off[nm] <= capped.details["truncation_estimate"][nm]
    bad = _line_difference(ref, _knots(_crack(0.75e-3, gear="gear3", pem=True, rpm=2280.0),
                                       2280.0, 5000.0))
    assert all(bad[nm] > 1e-3 for nm in SENSORS), bad


def test_knot_route_refuses_what_it_does_not_model():
    from models import testbed
    from models.description.gearbox import gearbox_from_dict, gearbox_to_dict
    from validation.spectrum.faulted_knots import knot_load_system

    d = gearbox_to_dict(testbed())  # stage 1 faulted (a table), stage 2 a series
    d["faults"] = [dict(gear="gear1", type="crack", tooth=0, depth=1e-3),
                   dict(gear="gear3", type="runout", tooth=0, amplitude=1e-6)]
    with pytest.raises(ValueError, match="transmission error on mesh 'stage2', whose "
                       "stiffness is a series"):
        knot_load_system(gearbox_from_dict(d), 1710.0, basis=BASIS)
    with pytest.raises(ValueError, match="no tabulated or faulted mesh stiffness"):
        knot_load_system(testbed(), 1710.0, basis=BASIS)


def test_unknown_route_is_one_line():
    from validation.spectrum.faulted import faulted_spectrum

    with pytest.raises(ValueError, match="route = 'time': expected 'auto', 'harmonic-balance'"):
        faulted_spectrum(None, (), 1710.0, 3000.0, housing_mass_kg=10.0, route="time")


def test_product_forcing_matches_dop853_and_needs_three_nodes():
    """A forcing amplitude ``beta(t) c(t)`` (two piecewise-linear factors: quadratic per
    interval) against the same DOP853 shooting with the product evaluated directly."""
    sysm, load, F, beta = _chain()
    c = 1.0 + 0.5 * np.cos(2 * np.pi * np.arange(sysm.knots) / 7.0)
    ref = _shooting(sysm, load, F, beta, factors=c[None, :])
    r = local_periodic_response(sysm, load, forcing_vectors=F, forcing_values=beta,
                                forcing_factors=c[None, :], nodes=5)
    assert np.abs(r.y - ref).max() <= 1e-9 * np.abs(ref).max()
    # the product taken as linear (no factors, beta * c at the knots) is another forcing
    lin = local_periodic_response(sysm, load, forcing_vectors=F, forcing_values=beta * c,
                                  nodes=5)
    assert np.abs(lin.y - ref).max() > 1e-4 * np.abs(ref).max()
    with pytest.raises(ValueError, match="nodes: expected >= 3 with forcing_factors"):
        local_periodic_response(sysm, load, forcing_vectors=F, forcing_values=beta,
                                forcing_factors=c[None, :], nodes=2)


@pytest.mark.slow  # ~5 s
def test_pitch_error_lines_and_mesh_force_match_the_harmonic_balance():
    """1 mm crack and a 10 um pitch error on gear 1 (stage 1 a revolution table, its
    transmission-error force -w k(t) e(t) a product of two knot-linear factors), 1710 rpm,
    lines to 3 kHz of the deflection, the housing and the stage 1 mesh force ``k (u + e) +
    c u'`` (exact coefficients of the interpolants): within the sum of the two routes'
    estimates of the harmonic balance (measured 4.0e-9 / 2.1e-8 / 1.3e-7).  Half the pitch
    error is off by far more (5e-1)."""
    from models import testbed
    from models.description.gearbox import gearbox_from_dict, gearbox_to_dict
    from models.sensors import HOUSING_MASS_KG, resolve
    from validation.spectrum.faulted_knots import knot_spectrum
    from validation.spectrum.healthy import predict_spectrum

    def gb(amplitude):
        d = gearbox_to_dict(testbed())
        d["faults"] = [dict(gear="gear1", type="crack", tooth=0, depth=1e-3),
                       dict(gear="gear1", type="pitch_error", tooth=3, amplitude=amplitude)]
        return gearbox_from_dict(d)

    names = [*SENSORS, "stage1.force"]

    def knots(g):
        return knot_spectrum(g, resolve(g, names), 1710.0, 3000.0, basis=BASIS,
                             housing_mass_kg=HOUSING_MASS_KG)

    kn = knots(gb(10e-6))
    hb = predict_spectrum(gb(10e-6), names, basis=BASIS, fmax_hz=3000.0,
                          fault_route="harmonic-balance")
    assert kn.success and hb.success, (kn.message, hb.message)
    diff = _line_difference(hb, kn)
    bad = _line_difference(hb, knots(gb(5e-6)))
    for nm in names:
        est = kn.details["truncation_estimate"][nm] + hb.details["truncation_estimate"][nm]
        assert diff[nm] <= est, (nm, diff[nm], est)
        assert bad[nm] > 100 * est, (nm, bad[nm])


def _faulted_config(tmp_path, extra=""):
    from validation.cli.main import main

    path = tmp_path / "faulted.toml"
    assert main(["config", "--out", str(path)]) == 0
    with open(path, "a") as fh:
        fh.write('\n[[faults]]\ngear = "gear1"\ntype = "crack"\ntooth = 0\ndepth = 1.0e-3\n'
                 + extra)
    return path


def test_cli_fault_route_knots_gives_the_harmonic_balance_lines(tmp_path, capsys):
    import json

    from validation.cli.main import main

    cfg = _faulted_config(tmp_path)
    out = {}
    for route in ("knots", "harmonic-balance"):
        capsys.readouterr()
        rc = main(["spectrum", "--config", str(cfg), "--basis", BASIS, "--fmax", "1000",
                   "--sensor", SENSORS[1], "--json", "--fault-route", route])
        assert rc == 0
        out[route] = json.loads(capsys.readouterr().out)
    assert "knot intervals" in out["knots"]["message"]
    a = {ln["harmonic"]: ln["amplitude"] for ln in out["knots"]["sensors"][SENSORS[1]]["lines"]}
    b = {ln["harmonic"]: ln["amplitude"]
         for ln in out["harmonic-balance"]["sensors"][SENSORS[1]]["lines"]}
    top = max(b.values())
    assert max(abs(a.get(k, 0.0) - b.get(k, 0.0)) for k in set(a) | set(b)) <= 1e-5 * top


def test_cli_fault_route_knots_refuses_a_series_mesh_error_in_one_line(tmp_path, capsys):
    from validation.cli.main import main

    cfg = _faulted_config(tmp_path, '\n[[faults]]\ngear = "gear3"\ntype = "runout"\n'
                                    'tooth = 0\namplitude = 1.0e-6\n')
    capsys.readouterr()
    out = tmp_path / "spec"
    rc = main(["spectrum", "--config", str(cfg), "--basis", BASIS, "--fault-route", "knots",
               "--out", str(out)])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1
    assert "whose stiffness is a series" in err
    assert not out.exists()

"""validation.amm.simulate: the nonlinear AMM integrator vs exact solutions.

References: matrix exponentials of the state matrix (linear constant-stiffness and
piecewise-constant systems, switch times computed here from the mesh frequencies), the
hand-calculated static mesh forces F = T_L / r_b4, energy balance, and the speed-profile
phase from the integral of the speed.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import scipy.linalg

from models import gearbox_from_dict, gearbox_to_dict
from models.description.gearbox import SpeedProfile
from models.testbed import testbed as tb
from validation.amm.model import build_amm
from validation.amm.simulate import SimulationError, simulate, static_state

RPM = 1710.0


def _gearbox(stiffness=None, backlash=1e-4, lam=0.0, torque=50.0, profile=None):
    d = gearbox_to_dict(tb())
    for m in d["meshes"]:
        if stiffness is not None:
            m["stiffness"] = dict(stiffness)
        m["backlash"] = backlash
        m["stiffness_ratio"] = lam
    d["load"]["torque"] = torque
    if profile is not None:
        d["operating"]["profile"] = profile
    return gearbox_from_dict(d)


def _model(gb, fix_motor=True, modes=2):
    # the integrator's tests: the small rigid+elastic modes basis (the default enriched
    # basis adds static shapes with modes far above 10 kHz, a stiffer problem than these
    # references need)
    return build_amm(gb, modes_per_plane=modes, basis="modes", fix_motor=fix_motor)


def _state_matrix(model, K):
    n = model.n
    Minv = np.linalg.inv(model.M)
    return np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ model.C]])


def _exact_step(model, K, t, y0, y_start_time=0.0):
    """y(t) of M x'' + C x' + K x = f from y0 at y_start_time (constant K)."""
    A = _state_matrix(model, K)
    n = model.n
    ys = np.concatenate([np.linalg.solve(K, model.f), np.zeros(n)])
    return np.array([ys + scipy.linalg.expm(A * (ti - y_start_time)) @ (y0 - ys) for ti in t])


# ------------------------------------------------------------------ linear references
def test_linear_constant_stiffness_vs_expm():
    # lambda = 1: the backlash function is the identity, so the model is linear
    gb = _gearbox(stiffness={"model": "constant"}, backlash=1e-4, lam=1.0)
    model = _model(gb)
    res = simulate(model, 0.01, n_out=41, initial="rest", rtol=1e-10, atol=1e-16)
    y0 = np.zeros(2 * model.n)
    ref = _exact_step(model, model.K_mean, res.t, y0)
    amp = np.ptp(ref[:, : model.n] @ model.W.T, axis=0)  # mesh deflection swing (m)
    err = np.max(np.abs(res.u_mesh - ref[:, : model.n] @ model.W.T), axis=0)
    assert np.all(err < 1e-6 * amp), (err, amp)
    scale = np.max(np.abs(ref[:, : model.n]), axis=0) + 1e-12
    assert np.max(np.abs(res.x - ref[:, : model.n]) / scale) < 1e-6
    assert np.max(np.abs(res.v - ref[:, model.n:])) < 1e-6 * np.max(np.abs(ref[:, model.n:]))
    # f = k u + c u' with lambda = 1
    k = np.array([m.mean for m in model.mesh_models])
    fm = (ref[:, : model.n] @ model.W.T) * k + (ref[:, model.n:] @ model.W.T) * model.mesh_damping
    assert np.allclose(res.f_mesh, fm, rtol=0, atol=1e-6 * np.max(np.abs(fm)))
    assert res.success and res.n_steps > 0 and res.nfev > res.n_steps


@pytest.mark.parametrize("method", ["Radau", "LSODA", "odeint"])
def test_implicit_methods_linear_vs_expm(method):
    gb = _gearbox(stiffness={"model": "constant"}, backlash=0.0, lam=0.0)
    model = _model(gb)
    res = simulate(model, 0.004, n_out=9, initial="rest", method=method, rtol=1e-9,
                   atol=1e-15)
    ref = _exact_step(model, model.K_mean, res.t, np.zeros(2 * model.n))
    u_ref = ref[:, : model.n] @ model.W.T
    assert np.max(np.abs(res.u_mesh - u_ref)) < 1e-4 * np.max(np.ptp(u_ref, axis=0))


def _switch_times(model, duration, rpm):
    """Level switch times of the rectangular meshes, from f_mesh and the duty cycle."""
    out = []
    for i, mm in enumerate(model.mesh_models):
        f = model.mesh_orders[i] * rpm / 60.0  # Hz
        d = mm.duty
        for n in range(int(duration * f) + 2):
            for ph in (n + d / 2, n + 1 - d / 2):
                if 0 < ph / f < duration:
                    out.append(ph / f)
    return sorted(out)


def test_piecewise_constant_stiffness_vs_expm_products():
    gb = _gearbox(stiffness={"model": "rectangular"}, backlash=1e-4, lam=1.0)
    model = _model(gb)
    duration = 0.006
    res = simulate(model, duration, n_out=25, initial="rest", rtol=1e-10, atol=1e-16)
    edges = [0.0] + _switch_times(model, duration, RPM) + [duration]
    assert len(edges) > 10
    n = model.n
    Minv = np.linalg.inv(model.M)
    y = np.zeros(2 * n)
    ref = np.empty((res.t.size, 2 * n))
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        ph = model.mesh_orders * RPM / 60.0 * 0.5 * (a + b)  # mid-interval phases
        K = model.K_from_mesh(model.mesh_stiffness(ph))
        A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ model.C]])
        ys = np.concatenate([np.linalg.solve(K, model.f), np.zeros(n)])
        sel = (res.t >= a) & (res.t <= b)
        for j in np.flatnonzero(sel):
            ref[j] = ys + scipy.linalg.expm(A * (res.t[j] - a)) @ (y - ys)
        y = ys + scipy.linalg.expm(A * (b - a)) @ (y - ys)
    u_ref = ref[:, :n] @ model.W.T
    amp = np.ptp(u_ref, axis=0)
    assert np.max(np.abs(res.u_mesh - u_ref) / amp) < 1e-6
    assert res.n_restarts == len(edges) - 2


# ------------------------------------------------------------------ statics
def test_static_mesh_deflection_hand_calculation():
    gb = _gearbox(stiffness={"model": "constant", "mean": 4.0e8}, backlash=1e-4, lam=0.0)
    model = _model(gb, modes=3)
    alpha = math.radians(15.5)
    rb2, rb3, rb4 = 0.080 * math.cos(alpha), 0.048 * math.cos(alpha), 0.064 * math.cos(alpha)
    F2 = 50.0 / rb4  # torque balance of the output shaft
    F1 = F2 * rb3 / rb2  # torque balance of the intermediate shaft
    uc = 0.5e-4
    x = static_state(model, [0.0, 0.0])
    u = model.W @ x
    assert u[1] == pytest.approx(F2 / 4e8 + uc, rel=1e-9)
    assert u[0] == pytest.approx(F1 / 4e8 + uc, rel=1e-9)
    # starting there, a short run at constant stiffness stays there
    res = simulate(model, 0.005, n_out=11)
    assert np.allclose(res.f_mesh, [F1, F2], rtol=1e-7)
    assert np.allclose(res.u_mesh, u, rtol=1e-9)


def test_static_deflection_follows_phase_of_sinusoidal_stiffness():
    gb = _gearbox(stiffness={"model": "sinusoidal", "mean": 4e8, "variation": 0.2},
                  backlash=0.0)
    model = _model(gb)
    F2 = 50.0 / (0.064 * math.cos(math.radians(15.5)))
    for p, k in ((0.0, 4.8e8), (0.5, 3.2e8), (0.25, 4e8)):
        u = model.W @ static_state(model, [p, p])
        assert u[1] == pytest.approx(F2 / k, rel=1e-9)


def test_zero_load_dead_zone_static_is_rest():
    gb = _gearbox(torque=0.0, backlash=1e-4, lam=0.0)
    model = _model(gb)
    x = static_state(model, [0.0, 0.0])
    assert np.allclose(x, 0.0, atol=1e-15)


def test_torque_driven_motor_static_start():
    gb = _gearbox(stiffness={"model": "constant", "mean": 4e8}, backlash=1e-4)
    model = _model(gb, fix_motor=False)
    assert "theta.motor" in model.dof_names
    res = simulate(model, 0.005, n_out=11)
    F2 = 50.0 / (0.064 * math.cos(math.radians(15.5)))
    assert np.allclose(res.f_mesh[:, 1], F2, rtol=1e-7)
    # the free drive train does not drift
    assert np.max(np.abs(res.v)) < 1e-6


# ------------------------------------------------------------------ energy
def test_energy_conserved_without_damping_and_decays_with_it():
    gb = _gearbox(stiffness={"model": "constant"}, backlash=1e-4, lam=1.0, torque=0.0)
    model = _model(gb)
    K = model.K_mean
    rng = np.random.default_rng(3)
    v0 = rng.standard_normal(model.n) * 1e-3
    undamped = dataclasses.replace(model, C=np.zeros_like(model.C),
                                   mesh_damping=np.zeros_like(model.mesh_damping))

    def energy(r, m):
        return 0.5 * np.einsum("ti,ij,tj->t", r.v, m.M, r.v) + 0.5 * np.einsum(
            "ti,ij,tj->t", r.x, K, r.x)

    r0 = simulate(undamped, 0.02, n_out=201, v0=v0, rtol=1e-10, atol=1e-16)
    e0 = energy(r0, undamped)
    assert np.max(np.abs(e0 - e0[0])) < 1e-6 * e0[0]
    r1 = simulate(model, 0.02, n_out=201, v0=v0, rtol=1e-10, atol=1e-16)
    e1 = energy(r1, model)
    assert e1[0] == pytest.approx(e0[0])
    assert np.all(np.diff(e1) <= 1e-9 * e1[0])
    assert e1[-1] < 0.9 * e1[0]


def test_backlash_impacts_with_no_contact_lose_no_energy():
    # lambda = 0, no load, no damping: free flight in the dead zone and elastic contact;
    # the energy stored is k/2 (|u| - u_c)^2 in contact
    gb = _gearbox(stiffness={"model": "constant"}, backlash=2e-5, lam=0.0, torque=0.0)
    model = _model(gb)
    model = dataclasses.replace(model, C=np.zeros_like(model.C),
                                mesh_damping=np.zeros_like(model.mesh_damping))
    v0 = np.zeros(model.n)
    v0[model.index("theta.gear1")] = 5.0  # rad/s: swings ~7e-5 m, beyond u_c
    r = simulate(model, 0.02, n_out=401, v0=v0, rtol=1e-10, atol=1e-16)
    k = np.array([m.mean for m in model.mesh_models])
    pen = np.maximum(np.abs(r.u_mesh) - 1e-5, 0.0)
    e = (0.5 * np.einsum("ti,ij,tj->t", r.v, model.M, r.v)
         + 0.5 * np.einsum("ti,ij,tj->t", r.x, model.K0, r.x) + 0.5 * (k * pen**2).sum(1))
    assert np.any(pen > 0)  # contacts happen
    assert np.any(np.all(pen == 0, axis=1))  # and free flight
    assert np.max(np.abs(e - e[0])) < 1e-5 * e[0]


# ------------------------------------------------------------------ speed profile
def test_speed_profile_phase_and_speed():
    prof = {"times_s": [0.0, 0.02, 0.04], "speeds_rpm": [600.0, 1710.0, 1710.0]}
    gb = _gearbox(stiffness={"model": "sinusoidal", "variation": 0.1}, profile=prof)
    model = _model(gb)
    res = simulate(model, 0.03, n_out=31, profile=True)
    w0, w1 = 600.0 * math.pi / 30, 1710.0 * math.pi / 30
    t = res.t
    acc = (w1 - w0) / 0.02
    angle = np.where(t <= 0.02, w0 * t + 0.5 * acc * t**2,
                     w0 * 0.02 + 0.5 * acc * 0.02**2 + w1 * (t - 0.02))
    assert np.allclose(res.phase[:, 0], 32 * angle / (2 * math.pi), rtol=1e-12)
    assert np.allclose(res.phase[:, 1], 32 * 48 / 80 * angle / (2 * math.pi), rtol=1e-12)
    assert np.allclose(res.motor_speed_rpm, np.interp(t, [0, 0.02], [600, 1710]))
    assert res.n_restarts == 1  # the corner at 0.02 s


def test_constant_profile_equals_constant_speed():
    prof = SpeedProfile((0.0, 1.0), (RPM, RPM))
    gb = _gearbox(stiffness={"model": "rectangular"})
    model = _model(gb)
    a = simulate(model, 0.004, n_out=9, rtol=1e-10, atol=1e-16)
    b = simulate(model, 0.004, n_out=9, profile=prof, rtol=1e-10, atol=1e-16)
    assert np.allclose(a.u_mesh, b.u_mesh, rtol=1e-8)
    assert a.n_restarts == b.n_restarts


def test_acceleration_loads_the_meshes_quasi_statically():
    # a slow ramp: the extra stage-2 force is the inertial torque of everything behind
    # gear4 (gear4 + output shaft + load) at the output acceleration, over r_b4
    prof = {"times_s": [0.0, 1.0], "speeds_rpm": [1000.0, 1600.0]}
    gb = _gearbox(stiffness={"model": "constant", "mean": 4e8}, backlash=0.0, profile=prof)
    model = _model(gb)
    res = simulate(model, 0.01, n_out=5, profile=True, t0=0.5, rtol=1e-10, atol=1e-16)
    from models.gears.derived import torsional_inertias

    inert = torsional_inertias(gb)
    alpha_out = 600.0 * math.pi / 30 * (32 / 80) * (48 / 64)  # rad/s^2 at the output
    rb4 = 0.064 * math.cos(math.radians(15.5))
    F2 = (50.0 + (inert["gear4"] + inert["load"]) * alpha_out) / rb4
    assert np.allclose(res.f_mesh[:, 1], F2, rtol=1e-6)


# ------------------------------------------------------------------ failures
def test_divergence_is_reported():
    model = _model(_gearbox(stiffness={"model": "constant"}))
    unstable = dataclasses.replace(model, C=-20 * model.C)
    with pytest.raises(SimulationError, match="diverged"):
        simulate(unstable, 0.5, n_out=11, max_deflection=1e-3)


def test_nonfinite_model_is_reported():
    model = _model(_gearbox(stiffness={"model": "constant"}))
    bad = dataclasses.replace(model, f=model.f * np.nan)
    with pytest.raises((SimulationError, ValueError)):
        simulate(bad, 0.001, n_out=3)


def test_bad_arguments():
    model = _model(_gearbox())
    with pytest.raises(ValueError, match="method"):
        simulate(model, 0.01, method="Euler")
    with pytest.raises(ValueError, match="duration"):
        simulate(model, -1.0)
    with pytest.raises(ValueError, match="initial"):
        simulate(model, 0.01, initial="moving")
    with pytest.raises(ValueError, match="profile"):
        simulate(model, 0.01, profile=True)


def test_odeint_piecewise_and_divergence():
    gb = _gearbox(stiffness={"model": "rectangular"}, backlash=1e-4, lam=1.0)
    model = _model(gb)
    a = simulate(model, 0.004, n_out=17, initial="rest", method="odeint", rtol=1e-10,
                 atol=1e-16)
    b = simulate(model, 0.004, n_out=17, initial="rest", method="DOP853", rtol=1e-10,
                 atol=1e-16)
    assert np.max(np.abs(a.u_mesh - b.u_mesh)) < 1e-5 * np.max(np.ptp(b.u_mesh, axis=0))
    unstable = dataclasses.replace(model, C=-20 * model.C)
    with pytest.raises(SimulationError, match="diverged|failed"):
        simulate(unstable, 0.5, n_out=101, method="odeint", max_deflection=1e-3)


# ------------------------------------------------------------------ faults
def _faulted(faults, **kw):
    d = gearbox_to_dict(_gearbox(**kw))
    d["faults"] = faults
    return gearbox_from_dict(d)


RUNOUT4 = {"gear": "gear4", "type": "runout", "tooth": 3, "amplitude": 8e-6}


def test_transmission_error_static_state_takes_up_the_error_in_the_bodies():
    # motor speed held, torque load: the drive train is statically determinate in torsion,
    # so the mesh forces stay T_L / r_b (the lateral deflections with them) and the bodies'
    # mesh deflection gives way by exactly e: u(e) = u(0) - e, F = k (u + e) unchanged
    from models.gears.transmission_error import mesh_transmission_error

    gb = _faulted([RUNOUT4])
    model = _model(gb)
    healthy = _model(_gearbox())
    ph = np.array([0.3, 7.6])
    e = np.array([0.0 if te is None else float(te.value(p)) for te, p in
                  zip((mesh_transmission_error(gb, i) for i in range(2)), ph, strict=True)])
    assert e[0] == 0.0 and abs(e[1]) > 1e-6
    assert math.isclose(e[1], 8e-6 * math.cos(2 * math.pi * (7.6 - 3) / 64), rel_tol=1e-14)
    u_e = model.W @ static_state(model, ph)
    u_0 = healthy.W @ static_state(healthy, ph)
    np.testing.assert_allclose(u_e, u_0 - e, rtol=0, atol=1e-10 * np.max(np.abs(u_0)))
    # negative control: the other sign of the convention would move u by +e
    assert np.max(np.abs(u_e - (u_0 + e))) > 1e-6


def test_simulation_names_the_faults_and_keeps_the_transmission_error(tmp_path):
    gb = _faulted([RUNOUT4, {"gear": "gear1", "type": "crack", "tooth": 1, "depth": 1e-3}])
    model = _model(gb)
    r = simulate(model, 0.004, dt_out=1e-4)
    assert r.faults == ("runout on gear4 tooth 3 (amplitude 8 um)",
                        "crack on gear1 tooth 1 (depth 1 mm at 45 deg)")
    assert "faults: runout on gear4" in repr(r)
    expect = 8e-6 * np.cos(2 * np.pi * (r.phase[:, 1] - 3) / 64)
    np.testing.assert_allclose(r.te_mesh[:, 1], expect, rtol=0, atol=1e-18)
    assert not np.any(r.te_mesh[:, 0])
    k = np.stack([m.value(r.phase[:, i]) for i, m in enumerate(model.mesh_models)], 1)
    cm = model.mesh_damping
    in_contact = (r.u_mesh + r.te_mesh) > model.backlash_half
    assert np.all(in_contact)
    F = k * (r.u_mesh + r.te_mesh - model.backlash_half) + cm * (r.v @ model.W.T)
    np.testing.assert_allclose(r.f_mesh, F, rtol=1e-12)
    back = type(r).load(r.save(tmp_path / "sim.npz"))
    np.testing.assert_array_equal(back.te_mesh, r.te_mesh)
    assert back.faults == r.faults
    healthy = simulate(_model(_gearbox()), 0.004, dt_out=1e-4)
    assert healthy.te_mesh is None and healthy.faults == ()
    fig = r.plot()
    assert "faults: runout on gear4 tooth 3" in fig.axes[0].get_title()
    import matplotlib.pyplot as plt

    plt.close(fig)


def test_simulate_outputs_state_the_faults(tmp_path, capsys):
    from validation.cli.main import main

    cfg = tmp_path / "faulted.toml"
    from models import dumps_gearbox

    cfg.write_text(dumps_gearbox(_faulted([RUNOUT4])))
    out = tmp_path / "sim"
    assert main(["simulate", "--config", str(cfg), "--duration", "0.02", "--out", str(out),
                 "--modes-per-plane", "2", "--basis", "modes"]) == 0
    line = capsys.readouterr().out
    assert "faults: runout on gear4 tooth 3 (amplitude 8 um)" in line
    import json

    summary = json.loads((out / "summary.json").read_text())
    assert summary["faults"] == ["runout on gear4 tooth 3 (amplitude 8 um)"]
    header = (out / "timeseries.csv").read_text().splitlines()[0].split(",")
    assert "stage2.transmission_error" in header

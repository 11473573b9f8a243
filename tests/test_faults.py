"""Tooth faults (models.gears.faults): checks, per-tooth stiffness over the revolution, errors.

Independent references: the face-width proportionality of every PEM term (a spall of width
w scales its pair by (L - w) / L), "a missing tooth removes exactly its pair's stiffness",
faults leave the stiffness untouched outside the faulty tooth's engagement, the Fourier
series of the interpolant vs numerical quadrature, K(t) from the long-period harmonics vs
the direct assembly.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from cli_run import run_main

from models import gearbox_from_dict, gearbox_to_dict, testbed, with_value
from models.description.gearbox import DescriptionError
from models.gears.derived import mesh_stiffness_model
from models.gears.faults import RevolutionStiffness, transmission_error
from models.gears.tooth_stiffness import mesh_pem


def _with_faults(faults, gb=None, pem=True):
    gb = testbed() if gb is None else gb
    if pem:
        gb = with_value(gb, "meshes[0].stiffness.model", "potential_energy")
    d = gearbox_to_dict(gb)
    d["faults"] = faults
    return gearbox_from_dict(d)


def _engaged(pem, tooth, z, p):
    """Phases where pair j = tooth (mod z) is in contact, and its local phase."""
    J, Q = pem.pairs_at(p)
    hit = np.isfinite(Q) & (np.mod(J, z) == tooth)
    on = hit.any(axis=1)
    q = np.where(hit, Q, -1.0).max(axis=1)
    return on, np.where(on, q, 0.0)


@pytest.mark.parametrize(
    "fault, path, words",
    [
        (dict(gear="gear9", type="crack", depth=1e-3), "faults[0].gear", "one of the gears"),
        (dict(gear="gear1", type="crack", tooth=32, depth=1e-3), "faults[0].tooth",
         "0 to 31"),
        (dict(gear="gear1", type="crack", tooth=-1, depth=1e-3), "faults[0].tooth", "0 to 31"),
        (dict(gear="gear1", type="crack", depth=5e-3), "faults[0].depth", "through"),
        (dict(gear="gear1", type="spall", length=1e-3, width=0.03), "faults[0].width",
         "face width"),
        (dict(gear="gear1", type="runout", amplitude=6e-5), "faults[0].amplitude",
         "backlash"),
        (dict(gear="gear1", type="pitch_error", amplitude=-6e-5), "faults[0].amplitude",
         "backlash"),
        (dict(gear="gear1", type="crack", width=1e-3, depth=1e-3), "faults[0].width",
         "no such size"),
        (dict(gear="gear1", type="spall", length=1e-3), "faults[0].width", "required"),
        (dict(gear="gear1", type="dent"), "faults[0].type", "one of"),
        (dict(gear="gear1", type="missing", size=1), "faults[0].size", "known"),
        (dict(gear="gear1", type="crack", depth=-1e-3), "faults[0].depth", "> 0"),
    ],
)
def test_bad_faults_name_the_field(fault, path, words):
    with pytest.raises(DescriptionError) as exc:
        _with_faults([fault], pem=False)
    msg = str(exc.value)
    assert msg.startswith(path + " = ") and words in msg and "\n" not in msg


def test_bad_fault_at_the_cli_is_one_line_exit_2(tmp_path):
    from models import dumps_gearbox

    text = dumps_gearbox(testbed()) + '\n[[faults]]\ngear = "gear2"\ntype = "crack"\n' \
        "tooth = 80\ndepth = 0.001\n"
    cfg = tmp_path / "bad.toml"
    cfg.write_text(text)
    out = run_main("info", "--config", cfg)  # main() in this process: tests/cli_run.py
    assert out.returncode == 2
    lines = [ln for ln in out.stderr.strip().splitlines() if ln]
    assert len(lines) == 1 and "faults[0].tooth = 80" in lines[0], out.stderr


def test_round_trip_through_toml():
    from models import dumps_gearbox, loads_gearbox

    gb = _with_faults([dict(gear="gear1", type="crack", tooth=3, depth=1e-3),
                       dict(gear="gear2", type="spall", tooth=7, length=1e-3, width=5e-3),
                       dict(gear="gear3", type="runout", amplitude=1e-5)], pem=False)
    assert loads_gearbox(dumps_gearbox(gb)) == gb
    assert gb.faults[0].angle_deg == 45.0 and gb.faults[2].tooth == 0


def test_crack_changes_only_its_tooth_and_deepens_monotonically():
    healthy = _with_faults([])
    base = mesh_stiffness_model(healthy, 0)
    pem = mesh_pem(healthy, 0)
    p = (np.arange(32 * 400) + 0.5) / 400
    on, _ = _engaged(pem, 5, 32, p)
    prev = base.value(p)
    dips = []
    for depth in (0.25e-3, 0.5e-3, 1.0e-3, 1.5e-3):
        gb = _with_faults([dict(gear="gear1", type="crack", tooth=5, depth=depth)])
        model = mesh_stiffness_model(gb, 0)
        assert isinstance(model, RevolutionStiffness) and model.cycles == 32
        k = model.value(p)
        assert np.allclose(k[~on], base.value(p[~on]), rtol=1e-10)
        assert np.all(k[on] < prev[on])
        prev = k
        dips.append(np.max(1 - k / base.value(p)))
    # the second mesh does not see a fault on gear1
    assert not isinstance(mesh_stiffness_model(gb, 1), RevolutionStiffness)
    print("crack depth 0.25/0.5/1/1.5 mm: largest mesh stiffness drop " +
          ", ".join(f"{d:.1%}" for d in dips))


def test_missing_tooth_removes_its_pair_and_spall_scales_it():
    healthy = _with_faults([])
    pem = mesh_pem(healthy, 0)
    z = 32
    p = (np.arange(z * 200) + 0.5) / 200
    k_h = pem.mesh_stiffness(p)
    on, q = _engaged(pem, 9, z, p)
    missing = mesh_stiffness_model(_with_faults([dict(gear="gear1", type="missing",
                                                      tooth=9)]), 0)
    # sampled and interpolated: compare at the sample phases
    ps = np.arange(z * missing.per_cycle) / missing.per_cycle
    on_s, q_s = _engaged(pem, 9, z, ps)
    ks = np.asarray(missing.samples)
    ref = pem.mesh_stiffness(ps) - np.where(on_s, pem.pair_stiffness(q_s), 0.0)
    assert np.allclose(ks, ref, rtol=1e-10)
    # spall of width w over a window of the path centred on the pitch point
    L, w, length = 0.02, 5e-3, 2e-3
    spall = mesh_stiffness_model(_with_faults([dict(gear="gear1", type="spall", tooth=9,
                                                    length=length, width=w)]), 0)
    s = pem.path_position(q_s)
    rho_pitch = pem.driver.base_radius * math.tan(pem.pressure_angle)
    inside = on_s & (np.abs(s - rho_pitch) <= length / 2)
    assert inside.sum() > 10
    pair = pem.pair_stiffness(q_s)
    ref = pem.mesh_stiffness(ps) - np.where(inside, pair * w / L, 0.0)
    assert np.allclose(np.asarray(spall.samples), ref, rtol=1e-10)
    assert k_h.min() > 0


def test_chipped_tooth_and_hunting_period():
    gb = _with_faults([dict(gear="gear1", type="chipped", tooth=2, length=1e-3, width=4e-3),
                       dict(gear="gear2", type="crack", tooth=11, depth=0.6e-3)])
    model = mesh_stiffness_model(gb, 0)
    assert model.cycles == math.lcm(32, 80) == 160
    assert model.mean < mesh_stiffness_model(_with_faults([]), 0).mean


def test_revolution_coefficients_are_those_of_the_interpolant():
    gb = _with_faults([dict(gear="gear1", type="crack", tooth=0, depth=1e-3)])
    model = mesh_stiffness_model(gb, 0)
    P = model.cycles
    n = len(model.samples)
    p = np.linspace(0, P, 16 * n + 1)
    k = model.value(p)
    c = model.revolution_coefficients(40)
    for j in (1, 2, 3, 32, 33):
        ref = np.trapezoid(k * np.exp(-2j * np.pi * j * p / P), p) / P
        assert c[j] == pytest.approx(ref, abs=1e-6 * model.mean)
    with pytest.raises(ValueError, match="revolution"):
        model.coefficients(3)


def test_transmission_errors():
    z = 32
    gb = _with_faults([dict(gear="gear1", type="runout", tooth=4, amplitude=2e-5)])
    p = np.linspace(0, 2 * z, 1001)
    e = transmission_error(gb, 0, p)
    assert np.allclose(e, 2e-5 * np.cos(2 * np.pi * (p - 4) / z), rtol=0, atol=1e-18)
    assert np.allclose(transmission_error(gb, 1, p), 0.0)
    gb = _with_faults([dict(gear="gear1", type="pitch_error", tooth=6, amplitude=1e-5)])
    pem = mesh_pem(gb, 0)
    p = (np.arange(z * 100) + 0.5) / 100
    on, _ = _engaged(pem, 6, z, p)
    e = transmission_error(gb, 0, p)
    assert np.all(e[~on] == 0) and np.all((e[on] > 0) & (e[on] < 1e-5))
    # weight of the faulty pair = its share of the mesh stiffness
    J, Q = pem.pairs_at(p[on])
    k = np.where(np.isfinite(Q), pem.pair_stiffness(np.nan_to_num(Q)), 0.0)
    share = np.where(np.mod(J, z) == 6, k, 0.0).sum(axis=1) / k.sum(axis=1)
    assert np.allclose(e[on], 1e-5 * share, rtol=1e-12)


def test_long_period_harmonics_reassemble_K():
    from validation.amm.model import build_amm
    from validation.faults.steady import long_fundamental_hz, long_period_system

    gb = _with_faults([dict(gear="gear1", type="crack", tooth=1, depth=1e-3)])
    model = build_amm(gb, 2, basis="modes", fix_motor=True)
    f0 = long_fundamental_hz(model)
    # gcd(mesh 1 / 32 = shaft of gear1, mesh 2)
    f_shaft = model.mesh_frequencies_hz[0] / 32
    assert f0 == pytest.approx(math.gcd(round(f_shaft * 1e6), round(
        model.mesh_frequencies_hz[1] * 1e6)) / 1e6, rel=1e-9)
    sys_ = long_period_system(model, n_harmonics=int(round(40 * model.mesh_frequencies_hz[0]
                                                        / f0)))
    t = np.array([0.0013, 0.0171])
    ph = model.phases(t)
    for ti, pi in zip(t, ph, strict=True):
        direct = model.K_from_mesh([m.value(pi[i]) for i, m in enumerate(model.mesh_models)])
        # truncated series of a piecewise-linear stiffness (steps smoothed over 1/128 cycle):
        # the tail beyond 40 mesh harmonics is ~1e-3 of the stiffness variation
        scale = np.abs(model.W[0][:, None] * model.W[0][None, :]).max() * 4e8
        assert np.abs(sys_.K_at(ti) - direct).max() < 2e-3 * scale


def test_runout_forcing_against_the_lti_solution():
    """Constant mesh stiffness: the steady state is LTI, x_1 = A(w)^-1 (-w k e_1) with the
    runout's complex amplitude e_1 = a/2 exp(-2 pi i tooth / z) at gear 1's shaft order."""
    from validation.amm.model import build_amm
    from validation.faults.steady import diagnosis_gearbox, long_fundamental_hz, steady_state

    a, tooth = 1.0e-5, 3
    base = with_value(testbed(), "meshes[1].stiffness.model", "constant")
    gb = diagnosis_gearbox(base, [dict(gear="gear1", type="runout", tooth=tooth,
                                       amplitude=a)], stiffness_model="constant")
    assert all(m.stiffness.model == "constant" for m in gb.meshes)
    model = build_amm(gb, 2, basis="modes", fix_motor=True)
    f0 = long_fundamental_hz(model)
    assert f0 == pytest.approx(5.7, rel=1e-12)  # gcd(28.5, 547.2)
    r = steady_state(model, n_harmonics=400)  # beyond both mesh frequencies
    k = model.mesh_models[0].mean
    h = int(round(model.mesh_frequencies_hz[0] / 32 / f0))  # shaft order 1 = harmonic 5
    w = 2 * np.pi * f0 * h
    A = model.K_mean - w**2 * model.M + 1j * w * model.C
    e1 = 0.5 * a * np.exp(-2j * np.pi * tooth / 32)
    x1 = np.linalg.solve(A, -model.W[0] * k * e1)
    H = (r.harmonics.size - 1) // 2
    assert np.allclose(r.X[H + h], x1, rtol=1e-9, atol=1e-9 * np.abs(x1).max())
    # nothing at the other harmonics but the static load
    others = [j for j in range(1, H + 1) if j != h]
    assert np.abs(r.X[H + np.array(others)]).max() < 1e-9 * np.abs(x1).max()

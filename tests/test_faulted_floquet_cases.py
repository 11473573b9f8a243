"""The local-fault Floquet route on the cases the first tests left out (validation.faults.floquet,
floquet.longperiod.localfault): faults on both meshes, every stiffness fault type, the driven gear,
transmission-error faults beside a crack, a fixed motor, other bases and no reduction, and
the knot intervals cut when the fastest mode asks for it.

Independent references:

* the truncated-Fourier-series model of the same gearbox over the long period
  (:func:`validation.faults.steady.long_period_system`) integrated by DOP853
  (:func:`floquet.longperiod.harmonic.long_period_monodromy`: no knots, no collocation, no
  repetition), converging in its harmonics.  On the sinusoidal testbed the healthy
  stiffness is exact in both models, so the exponents themselves are compared; the series
  of the faulted mesh (its kinks and steps at the faulty tooth's contact changes) converges
  slowly, so its error at 2 kHz and 8 kHz is measured and a fall with the harmonics is
  required as well as agreement;
* the long fundamental from the gear speeds in rational arithmetic (the tooth counts and the
  description's speed);
* the knot-by-knot DOP853 monodromy of tests/test_localfault.py for the cut intervals.
"""

import json
import math
import sys
from fractions import Fraction

import numpy as np
import pytest
from test_faulted_floquet import (
    CUTOFF,
    _cli,
    _exponents,
    _on,
    _series_exponents,
)

import floquet.longperiod.localfault as localfault
from floquet.hill import match_exponents
from floquet.longperiod.localfault import local_fault_monodromy
from models import testbed
from validation.faults.floquet import local_fault_system
from validation.faults.steady import diagnosis_gearbox

CRACK = dict(gear="gear1", type="crack", tooth=0, depth=1e-3)
SPALL3 = dict(gear="gear3", type="spall", tooth=5, length=2e-3, width=4e-3)


def _gb(faults, stiffness="potential_energy"):
    return diagnosis_gearbox(testbed(), faults, stiffness_model=stiffness)


#: The local-fault results of this module by their inputs: several tests compare against the
#: same gearbox's (the 1 mm crack on gear 1, on either testbed); read only.
_LOCAL: dict = {}


def _local(gb, **kw):
    kw.setdefault("cutoff_hz", CUTOFF)
    key = (gb, tuple(sorted(kw.items())))  # the description itself (a Gearbox's repr is short)
    if key not in _LOCAL:
        system, info = local_fault_system(gb, **kw)
        _LOCAL[key] = (local_fault_monodromy(system), info, system)
    return _LOCAL[key]


def _rational_gcd(values):
    """gcd of positive rationals."""
    num = math.gcd(*(int(v * math.lcm(*(w.denominator for w in values))) for v in values))
    return Fraction(num, math.lcm(*(w.denominator for w in values)))


def _speeds(gb):
    """Gear rotation frequencies (Hz) and mesh frequencies, exact rationals from the teeth
    and the motor speed (the input shaft carries gear 1; the train is gear1-gear2, gear3
    (on gear 2's shaft)-gear4)."""
    z = {g.name: g.teeth for g in gb.gears}
    f = {"gear1": Fraction(str(gb.operating.speed_rpm)) / 60}
    f["gear2"] = f["gear1"] * z["gear1"] / z["gear2"]
    f["gear3"] = f["gear2"]
    f["gear4"] = f["gear3"] * z["gear3"] / z["gear4"]
    mesh = [f["gear1"] * z["gear1"], f["gear3"] * z["gear3"]]
    return f, mesh


def _expected_fundamental(gb, faulty_gears):
    """Long fundamental of the stiffness: each mesh repeats after a revolution of its faulty
    gears (their lcm in teeth), else after a mesh cycle."""
    z = {g.name: g.teeth for g in gb.gears}
    _, mesh = _speeds(gb)
    per_mesh = []
    for fm, m in zip(mesh, gb.meshes, strict=True):
        c = math.lcm(1, *(z[g] for g in faulty_gears if g in (m.driver, m.driven)))
        per_mesh.append(fm / c)
    return _rational_gcd(per_mesh)


# ------------------------------------------------------------------ both meshes faulted
def test_two_faulted_meshes_knot_grid_and_interval_counts():
    """Crack on gear 1 and spall on gear 3: both meshes on knots, the grids (256 per mesh
    cycle over the long period) refined to their lcm.  The spall adds the intervals of its
    window only: the spalled tooth is in contact for ``length / base pitch`` of a mesh cycle
    around the pitch point, once per revolution of gear 3 (plus the sample intervals at
    the window's ends); its two passes in the long period
    are one gear-3 revolution (16 healthy periods) apart, at the same healthy phase and with
    mesh 1 healthy at both, so they are the same intervals (measured: 430 added for a
    window of 423)."""
    from models.gears.tooth_stiffness import mesh_pem

    gb = _gb([CRACK, SPALL3])
    r, info, _ = _local(gb)
    r1, info1, _ = _local(_gb([CRACK]))
    assert r.success and r1.success, (r.message, r1.message)
    f0 = _expected_fundamental(gb, ["gear1", "gear3"])
    _, mesh = _speeds(gb)
    assert info["fundamental_hz"] == pytest.approx(float(f0), rel=1e-12)
    grids = [int(fm / f0) * 256 for fm in mesh]
    assert info["knots"] == math.lcm(*grids) == info1["knots"]
    assert info["repeats"] == _rational_gcd(mesh) / f0
    n1 = r1.result.integration["intervals"]
    added = r.result.integration["intervals"] - n1
    pem = mesh_pem(gb, 1)
    knots_per_cycle = info["knots"] // int(mesh[1] / f0)
    window = SPALL3["length"] / pem.base_pitch * knots_per_cycle
    # plus the coarse (mesh-2 grid) sample intervals at the window's two ends, each cut
    # into q = N / N_2 knot intervals
    q = info["knots"] // grids[1]
    assert window - 1 <= added <= window + 2 * q + 2, (added, window, q)
    # the exponents move (the spall is seen) but by less than half the family spacing
    e, e1 = _exponents(r.result), _exponents(r1.result)
    d = e - _on(e, e1)
    assert np.abs(d).max() > 1e-5
    assert np.abs(d.imag).max() < 0.1 * np.pi * float(f0)


@pytest.mark.slow
def test_two_faulted_meshes_match_the_converging_series():
    """Sinusoidal testbed, crack on gear 1 and spall on gear 3 (both meshes on knots): the
    exponents against the series model's, whose error falls with its harmonics (measured
    1.5e-4 at 2 kHz, 1.2e-5 at 8 kHz, of a fault effect of 0.018 1/s).  Negative control:
    the crack alone is far from the two-fault series."""
    gb = _gb([CRACK, SPALL3], None)
    r, _, _ = _local(gb)
    assert r.success, r.message
    e = _exponents(r.result)
    diff = {top: float(np.abs(e - _on(e, _series_exponents(gb, top))).max())
            for top in (2000.0, 8000.0)}
    assert diff[8000.0] < diff[2000.0] / 5, diff
    e_crack = _exponents(_local(_gb([CRACK], None))[0].result)
    spall_effect = float(np.abs(e - _on(e, e_crack)).max())
    assert diff[8000.0] < 0.02 * spall_effect, (diff, spall_effect)


# ------------------------------------------------------------------ fault types, gear 2
@pytest.fixture(scope="module")
def healthy_pem():
    r, info, _ = _local(_gb([]))
    assert r.success and info["repeats"] == 1, r.message
    return _exponents(r.result)


@pytest.mark.parametrize("fault", [
    dict(gear="gear1", type="spall", tooth=3, length=2e-3, width=5e-3),
    dict(gear="gear1", type="chipped", tooth=3, length=2e-3, width=5e-3),
    dict(gear="gear1", type="missing", tooth=3),
    dict(gear="gear2", type="crack", tooth=3, depth=1e-3),
    dict(gear="gear2", type="missing", tooth=7),
], ids=lambda f: f"{f['type']}-{f['gear']}")
def test_each_stiffness_fault_type(fault, healthy_pem):
    """Each stiffness fault: a success within the estimate, the long fundamental of the
    faulty gear's revolution (rational arithmetic), the exponents moved off the healthy
    gearbox's (the fault is seen) yet less than a tenth of half the family spacing
    ``pi / T`` from them (the unfolding's margin: a missing tooth, the largest change,
    measured 0.16 / 0.065 1/s of real part and 3.8 % / 0.75 % of pi/T on gear 1 / gear 2;
    the spall 0.1 %)."""
    gb = _gb([fault])
    r, info, system = _local(gb)
    assert r.success, r.message
    assert r.error_estimate <= 1e-8
    f0 = _expected_fundamental(gb, [fault["gear"]])
    assert info["fundamental_hz"] == pytest.approx(float(f0), rel=1e-12)
    assert system.period == pytest.approx(1 / float(f0), rel=1e-12)
    e = _exponents(r.result)
    d = e - _on(e, healthy_pem)
    assert np.abs(d).max() > 1e-4, np.abs(d).max()
    assert np.abs(d.imag).max() < 0.1 * np.pi * float(f0), np.abs(d.imag).max()


@pytest.mark.slow
def test_missing_tooth_matches_the_converging_series():
    """A missing tooth on gear 1, the largest stiffness change (the fault moves an exponent
    by 0.46 1/s), sinusoidal testbed: against the series model at 8 and 16 kHz (measured
    4.5e-4 and 3.4e-5; 2.5e-3 at 2 kHz: the series is pre-asymptotic below 8 kHz).
    Symmetry: the tooth five later (five gear-1 mesh cycles = three gear-3 ones = one healthy
    period: the whole system shifted in time) gives the same exponents; negative control: a
    missing tooth on gear 2 does not."""
    missing = dict(gear="gear1", type="missing", tooth=3)
    gb = _gb([missing], None)
    r, _, _ = _local(gb)
    assert r.success, r.message
    e = _exponents(r.result)
    e_h = _on(e, _exponents(_local(_gb([dict(CRACK, depth=1e-7)], None))[0].result))
    effect = float(np.abs(e - e_h).max())
    diff = {top: float(np.abs(e - _on(e, _series_exponents(gb, top))).max())
            for top in (8000.0, 16000.0)}
    assert effect > 0.1
    assert diff[16000.0] < diff[8000.0] / 5, diff
    assert diff[16000.0] < 2e-4 * effect, (diff, effect)
    shifted = _exponents(_local(_gb([dict(missing, tooth=8)], None))[0].result)
    assert np.abs(e - _on(e, shifted)).max() < 1e-8
    other = _exponents(_local(_gb([dict(missing, gear="gear2")], None))[0].result)
    assert np.abs(e - _on(e, other)).max() > 1e3 * diff[16000.0]


# ------------------------------------------------------------- transmission-error faults
@pytest.fixture(scope="module")
def crack_alone():
    r0, info0, _ = _local(_gb([CRACK]))
    assert r0.success, r0.message
    half = _exponents(_local(_gb([dict(CRACK, depth=0.5e-3)]))[0].result)
    return _exponents(r0.result), info0, half


@pytest.mark.parametrize("te", [dict(gear="gear4", type="runout", tooth=0, amplitude=1e-5),
                                dict(gear="gear2", type="pitch_error", tooth=3,
                                     amplitude=1e-5)],
                         ids=lambda f: f"{f['type']}-{f['gear']}")
def test_transmission_error_faults_leave_the_crack_exponents(te, crack_alone):
    """Runout and pitch errors force the gearbox but leave its stiffness: beside a crack on
    gear 1 the long period is the crack's (that of the stiffness, from the teeth) and the
    exponents are the crack's own (the same equations: to round-off).  Before, a runout on
    gear 4 lengthened the period to 2.85 Hz and lost two damped exponents below round-off;
    a pitch error on gear 2 makes the faulted mesh model span lcm(32, 80) mesh cycles, of
    which one revolution of gear 1 is used.  Negative control: half the crack depth moves
    the exponents far outside."""
    e0, info0, half = crack_alone
    r, info, _ = _local(_gb([CRACK, te]))
    assert r.success, r.message
    assert info["fundamental_hz"] == pytest.approx(
        float(_expected_fundamental(_gb([CRACK]), ["gear1"])), rel=1e-12)
    assert info["knots"] == info0["knots"]
    e = _exponents(r.result)
    assert e.size == e0.size
    assert np.abs(e - _on(e, e0)).max() <= 1e-10
    assert np.abs(e - _on(e, half)).max() > 1e-4


# ------------------------------------------------------- fixed motor, bases, no reduction
@pytest.mark.slow
def test_sinusoidal_testbed_crack_free_and_fixed_motor_match_the_series():
    """Sinusoidal testbed + crack on gear 1: stage 1 on knots, stage 2 a series in the
    base.  Free motor (rigid rotation deflated): against the series model, converging with
    its harmonics (measured 1.8e-5 / 6.8e-6 / 1.35e-6 at 2 / 4 / 8 kHz, of a crack effect
    of 0.016 1/s).  Prescribed motor speed (no rigid-body mode to deflate): against the
    series model of the same fixed-motor AMM at 2 kHz (measured 1.8e-5, the same
    truncation).  Negative control: the two motors' exponents are far apart."""
    from validation.amm.model import build_amm

    gb = _gb([CRACK], None)
    r, info, _ = _local(gb)
    assert r.success, r.message
    assert info["knot_meshes"] == ["stage1"] and info["series_meshes"] == ["stage2"]
    free = _exponents(r.result)
    diff = {top: float(np.abs(free - _on(free, _series_exponents(gb, top))).max())
            for top in (2000.0, 8000.0)}
    assert diff[8000.0] < diff[2000.0] / 5, diff
    assert diff[8000.0] < 1e-5, diff
    r, info, _ = _local(gb, fix_motor=True)
    assert r.success, r.message
    assert info["rigid_body_modes"] == 0
    assert info["full_n_dof"] == build_amm(gb, fix_motor=True).M.shape[0]
    e = _exponents(r.result)
    fixed = float(np.abs(e - _on(e, _series_exponents(gb, 2000.0, fix_motor=True))).max())
    assert fixed < 2 * diff[2000.0], (fixed, diff)
    assert np.abs(e - _on(e, free)).max() > 1e3 * fixed


def test_cut_knot_intervals_against_knot_by_knot_integration():
    """Coarse knots (6 per base period of the 3-DOF chain: |lambda| h = 1.9 > 1.5): the
    intervals are cut in two; the estimate (multipliers, and exponents in 1/s) stays the
    coarse solve's error against DOP853 knot by knot, and the result is far more accurate
    than uncut (measured 5.5e-11 against 4.7e-8; estimates 1.2e-6 against 5.0e-5)."""
    sys.path.insert(0, str(__import__("pathlib").Path(__file__).parent))
    from test_localfault import _chain, _max_multiplier_difference, _reference_monodromy

    s = _chain(knots_per_period=6, window=(7, 11))
    ref = _reference_monodromy(s)
    r = local_fault_monodromy(s, tol=1e-4)
    assert r.result.integration["subdivision"] == 2
    assert "cut into 2" in r.message
    err = _max_multiplier_difference(r.result.multipliers, ref)
    err_coarse = _max_multiplier_difference(r.coarse.multipliers, ref)
    assert err_coarse <= 1.01 * r.error_estimate + 1e-11, (err_coarse, r.error_estimate)
    assert err <= 1e-9, err
    # the exponent-level estimate (1/s) bounds the coarse solve's exponent error the same way
    mu_ref = np.linalg.eigvals(ref)
    mu_c = np.asarray(r.coarse.multipliers)
    ia, ib = match_exponents(mu_c, mu_ref)
    ex_err = float(np.abs(np.log(mu_c[ia] / mu_ref[ib])).max()) / s.period
    est = r.result.integration["exponent_error_estimate"]
    assert ex_err <= 1.01 * est + 1e-10, (ex_err, est)
    # negative control: not cut (the limit raised), the same knots are 100x less accurate
    lim = localfault.MAX_LAMBDA_H
    try:
        localfault.MAX_LAMBDA_H = 1e9
        r2 = local_fault_monodromy(s, tol=1e-4)
    finally:
        localfault.MAX_LAMBDA_H = lim
    assert r2.result.integration["subdivision"] == 1
    assert _max_multiplier_difference(r2.result.multipliers, ref) > 100 * err
    assert r2.error_estimate > 10 * r.error_estimate


def test_cli_modes_basis_unreduced(faulted_toml):
    """``--basis modes --cutoff-hz 0``: every elastic DOF kept (the model's DOF less the
    held motor angle), no reduction reported, a success; a negative cutoff is one line, exit
    2."""
    from models.description.gearbox import load_gearbox
    from validation.amm.model import build_amm

    r = _cli("floquet", "--config", str(faulted_toml), "--basis", "modes", "--cutoff-hz",
             "0", "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["route"] == "local-fault monodromy"
    assert d["success"], d["message"]
    assert d["reduction"] is None
    n = build_amm(load_gearbox(faulted_toml), basis="modes").M.shape[0]
    # the speed-driven motor's angle held (as modes does): one DOF fewer, no rigid mode
    assert d["motor"] == "held"
    assert d["n_dof"] == n - 1 and d["rigid_body_modes"] == 0
    assert len(d["exponents"]) == 2 * d["n_dof"]  # frequencies_hz: once per conjugate pair
    assert len(d["frequencies_hz"]) < len(d["exponents"])
    bad = _cli("floquet", "--config", str(faulted_toml), "--cutoff-hz", "-5")
    assert bad.returncode == 2
    assert len(bad.stderr.strip().splitlines()) == 1 and "cutoff_hz" in bad.stderr


def test_streamed_product_is_the_plain_time_ordered_product():
    """The monodromy multiplied a few base phases at a time, base periods of one kind
    sharing a product (chunks of one distinct interval: a group per phase), against the
    plain product of every knot interval's propagator in time order, with Phi(t) sampled
    along it for the centroid rule (no kinds, no streaming; the same propagators: an
    assembly check, to round-off); the physics is checked against DOP853 in
    tests/test_localfault.py."""
    sys.path.insert(0, str(__import__("pathlib").Path(__file__).parent))
    from test_localfault import _chain

    from floquet._propagate import ScaledState
    from floquet.longperiod._knots import knot_block, knot_intervals, streamed_monodromy

    s = _chain()
    st = ScaledState(s.mean_system())
    keys, labels = knot_intervals(s, 0.0)
    Nb = s.knots // s.repeats
    block, _ = knot_block(st, s, keys, 3)
    E = block(keys)
    per_period = 8
    Phi, seq = np.eye(2 * s.n), []
    for k, lab in enumerate(labels):  # time order
        if k % (Nb // per_period) == 0:
            seq.append(Phi)
        Phi = E[lab] @ Phi
    for pp in (0, per_period):
        Phi2, kinds, samples = streamed_monodromy(block, keys, labels, Nb, s.repeats,
                                                  2 * s.n, pp, chunk=1)
        assert kinds == 2
        assert np.abs(Phi2 - Phi).max() <= 1e-13 * np.abs(Phi).max()
        if pp:
            ref = np.asarray(seq)
            assert np.abs(samples - ref).max() <= 1e-13 * np.abs(ref).max()
    # and through the public route: chunk 1 against the default
    a = local_fault_monodromy(s, chunk=1).result.multipliers
    b = local_fault_monodromy(s).result.multipliers
    assert np.abs(np.asarray(a) - np.asarray(b)).max() <= 1e-13

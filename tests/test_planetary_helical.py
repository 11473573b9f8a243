"""The helical (three-dimensional) planetary stage against closed forms and proved structure.

Each check has its negative control: a structural change (a helix angle at the beta = 0
checks, the wrong hand at the thrust balance, unequal spacing at the mode structure) that
the same assertion shows failing.
"""

import dataclasses
import math
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from scipy.linalg import eigh

from models import load_gearbox
from models.core.planetary import lumped_planetary, planetary_matrices
from models.core.planetary_helical import (
    helical_matrices,
    helical_planetary,
    helical_planetary_ltp,
    helical_springs,
    normal_axial_components,
    stage_hands,
)
from models.core.planetary_helical_modes import classify_helical_modes
from models.core.planetary_ltp import planetary_ltp
from models.description.errors import DescriptionError

EXAMPLES = Path(__file__).resolve().parents[1] / "models" / "examples"
rep = dataclasses.replace

#: Representative axial and tilt supports (SI) put on the Lin & Parker example.
K_AX = {"carrier": 3e8, "ring": 5e8, "sun": 1e8}
K_TILT = {"carrier": 2e7, "ring": 4e7, "sun": 1e7}
K_BEARING_AX, K_BEARING_TILT = 2e8, 3e7


@pytest.fixture(scope="module")
def lp_stage():
    return load_gearbox(EXAMPLES / "lin_parker_1999.toml").planetary[0]


def stage3d(st, beta=0.0, tilts=True, count=None, hand="right", positions=None):
    """The Lin & Parker stage with axial (and tilt) supports and a helix angle."""
    members = {m: rep(getattr(st, m), axial_stiffness=K_AX[m],
                      tilt_stiffness=K_TILT[m] if tilts else None)
               for m in ("sun", "ring", "carrier")}
    planet = rep(st.planet, bearing_axial_stiffness=K_BEARING_AX,
                 bearing_tilt_stiffness=K_BEARING_TILT if tilts else None,
                 count=count or st.planet.count, positions_deg=positions)
    return rep(st, **members, planet=planet, helix_angle_deg=beta or None,
               sun_hand=hand if beta else None)


# ------------------------------------------------------------------ beta = 0
@pytest.mark.parametrize("tilts", [True, False])
def test_beta_zero_planar_block_is_the_planar_model_bit_for_bit(lp_stage, tilts):
    hp = helical_planetary(stage3d(lp_stage, 0.0, tilts))
    M, K, G, Ko = helical_matrices(hp)
    m0, k0, g0, ko0 = planetary_matrices(lumped_planetary(lp_stage))
    n0 = m0.shape[0]
    for a, b in ((M, m0), (K, k0), (G, g0), (Ko, ko0)):
        assert np.array_equal(a[:n0, :n0], b)
    assert not np.any(K[:n0, n0:]) and not np.any(M[:n0, n0:])  # decoupled
    # the periodic model: K0, C (mesh damping along the rows) and the mesh rows
    st = rep(stage3d(lp_stage, 0.0, tilts), mesh_damping_ratio=0.03)
    ltp3 = helical_planetary_ltp(st, 500.0)
    ltp0 = planetary_ltp(rep(lp_stage, mesh_damping_ratio=0.03), 500.0)
    assert np.array_equal(ltp3.K0[:n0, :n0], ltp0.K0)
    assert np.array_equal(ltp3.C[:n0, :n0], ltp0.C)
    assert np.array_equal(ltp3.W[:, :n0], ltp0.W) and not np.any(ltp3.W[:, n0:])
    assert ltp3.phases.tolist() == ltp0.phases.tolist()
    # control: a helix angle of 10 deg changes the planar block and couples the axial one
    M1, K1, *_ = helical_matrices(helical_planetary(stage3d(lp_stage, 10.0, tilts)))
    assert not np.array_equal(K1[:n0, :n0], k0)
    assert np.abs(K1[:n0, n0:]).max() > 1e-3 * np.abs(k0).max()


def _axial_closed_form(st, N):
    """Axial frequencies (Hz) at beta = 0 by hand: sun and ring alone on their thrust
    springs, N - 1 planets against their bearings (carrier still), and the carrier with the
    planets in phase (a two-mass chain)."""
    m_c, m_r, m_s, m_p = st.carrier.mass, st.ring.mass, st.sun.mass, st.planet.mass
    w = [math.sqrt(K_AX["sun"] / m_s), math.sqrt(K_AX["ring"] / m_r)]
    w += [math.sqrt(K_BEARING_AX / m_p)] * (N - 1)
    kk = np.array([[K_AX["carrier"] + N * K_BEARING_AX, -N * K_BEARING_AX],
                   [-N * K_BEARING_AX, N * K_BEARING_AX]])
    w += list(np.sqrt(eigh(kk, np.diag([m_c, N * m_p]), eigvals_only=True)))
    return np.sort(np.array(w)) / (2 * math.pi)


@pytest.mark.parametrize("N", [3, 4])
def test_beta_zero_axial_modes_decouple_to_the_closed_form(lp_stage, N):
    st = stage3d(lp_stage, 0.0, tilts=False, count=N)
    hp = helical_planetary(st)
    M, K, *_ = helical_matrices(hp)
    n0 = hp.planar.size
    f_axial = np.sqrt(eigh(K[n0:, n0:], M[n0:, n0:], eigvals_only=True)) / (2 * math.pi)
    ref = _axial_closed_form(st, N)
    assert np.max(np.abs(f_axial - ref) / ref) < 1e-12
    # the whole model holds them (decoupled), and its in-plane ones are the planar model's
    w2_all = eigh(K, M, eigvals_only=True)  # (rad/s)^2; the free rotation's 0 in both
    m0, k0, *_ = planetary_matrices(lumped_planetary(rep(lp_stage, planet=rep(
        lp_stage.planet, count=N))))
    both = np.sort(np.concatenate([eigh(k0, m0, eigvals_only=True), (2 * math.pi * ref) ** 2]))
    assert np.max(np.abs(w2_all - both)) < 1e-11 * both.max()
    # control: at beta = 10 deg the sun's axial frequency is no longer a natural frequency
    M1, K1, *_ = helical_matrices(helical_planetary(stage3d(lp_stage, 10.0, False, N)))
    f1 = np.sqrt(np.clip(eigh(K1, M1, eigvals_only=True), 0, None)) / (2 * math.pi)
    f_sun = math.sqrt(K_AX["sun"] / lp_stage.sun.mass) / (2 * math.pi)
    assert np.min(np.abs(f1 - f_sun)) / f_sun > 1e-3


# ------------------------------------------------------------------ thrust balance
def _static_mesh_forces(hp, torque):
    """Static solution under a sun torque (carrier held in rotation by a stiff support):
    the normal mesh loads ``k delta`` (N) of the 2N meshes and the displacements."""
    M, K, *_ = helical_matrices(hp)
    springs = helical_springs(hp)
    f = np.zeros(hp.size)
    r_bs = lp_base_radius(hp)
    f[8] = torque / r_bs  # the sun's u = r_bs theta
    k_c = 1e12  # the carrier held in rotation (reacts the torque)
    K = K.copy()
    K[2, 2] += k_c
    q = np.linalg.solve(K, f)
    loads = {(s.kind, s.planet): s.stiffness * float(s.row @ q) for s in springs
             if s.kind in ("sun_mesh", "ring_mesh")}
    return loads, q, r_bs


def lp_base_radius(hp):
    """r_bs from the pitch radius of the sun mesh and its working pressure angle."""
    return hp.pitch_sun[0] * math.cos(hp.planar.alpha_s)


@pytest.mark.parametrize("tilts", [True, False])
def test_thrust_balance_on_planets_and_sun_thrust_is_tan_beta_b_times_tangential(lp_stage,
                                                                                   tilts):
    torque = 500.0  # N m on the sun
    hp = helical_planetary(stage3d(lp_stage, 20.0, tilts))
    loads, q, r_bs = _static_mesh_forces(hp, torque)
    nz_s, nz_r = normal_axial_components(hp)
    N = hp.planet_count
    c = math.cos(hp.beta_b)
    scale = max(abs(v) for v in loads.values())
    for j in range(N):  # axial mesh forces on each planet cancel
        axial = loads["sun_mesh", j] * nz_s + loads["ring_mesh", j] * nz_r
        assert abs(axial) < 1e-9 * scale
    # the sun's thrust: tan(beta_b) times its tangential force T / r_bs (closed form), the
    # reaction of its thrust spring; its direction the screw rule (a right-hand screw turned
    # counter-clockwise about +z against a resisting nut is driven along +z); the ring
    # carries the opposite, the carrier none
    thrust = K_AX["sun"] * q[hp.index(2)]
    hand = stage_hands(stage3d(lp_stage, 20.0))["sun"]
    expected = hand * math.tan(hp.beta_b) * torque / r_bs
    assert thrust * expected > 0
    assert abs(abs(thrust) - abs(expected)) < 1e-9 * abs(expected)
    transverse = sum(loads["sun_mesh", j] for j in range(N)) * c
    assert abs(transverse * r_bs - torque) < 1e-9 * torque
    assert abs(K_AX["ring"] * q[hp.index(1)] + thrust) < 1e-9 * abs(expected)
    assert abs(K_AX["carrier"] * q[hp.index(0)]) < 1e-9 * abs(expected)
    # control: a ring of the sun's hand (the wrong hand for an internal mesh with the
    # planets) leaves every planet a net thrust of 2 tan(beta_b) times its transverse load
    wrong = dataclasses.replace(hp, hands={"sun": 1, "planet": -1, "ring": 1})
    loads_w, q_w, _ = _static_mesh_forces(wrong, torque)
    nz_s, nz_r = normal_axial_components(wrong)
    axial = loads_w["sun_mesh", 0] * nz_s + loads_w["ring_mesh", 0] * nz_r
    assert abs(axial) > 0.5 * math.sin(hp.beta_b) * abs(loads_w["sun_mesh", 0])
    assert abs(K_AX["carrier"] * q_w[hp.index(0)]) > 0.5 * abs(expected)


def test_spur_stage_has_no_thrust(lp_stage):
    hp = helical_planetary(stage3d(lp_stage, 0.0))
    _, q, _ = _static_mesh_forces(hp, 500.0)
    assert not np.any(q[hp.planar.size:])


# ------------------------------------------------------------------ modal structure
def _types(st, tilts):
    hp = helical_planetary(st, tilts=tilts)
    M, K, *_ = helical_matrices(hp)
    w2, v = eigh(K, M)
    f = np.sqrt(np.clip(w2, 0, None)) / (2 * math.pi)
    types, mult = classify_helical_modes(f, v, hp, rtol=1e-6)
    groups = Counter()
    seen = set()
    for i, (t, m) in enumerate(zip(types, mult, strict=True)):
        key = (t, int(m), round(float(f[i]), 3))
        if key not in seen:
            seen.add(key)
            groups[(t, int(m))] += 1
    return dict(Counter(types)), dict(groups)


@pytest.mark.parametrize("N", [3, 4, 5])
@pytest.mark.parametrize("tilts", [True, False])
def test_eritenel_parker_mode_structure(lp_stage, N, tilts):
    """Rotational-axial modes single, translational-tilting in pairs, planet modes N - 3
    times (Eritenel & Parker 2009): 12 / 12 pairs / 6 with tilts, 10 / 7 / 4 without."""
    per = 6 if tilts else 4
    counts, groups = _types(stage3d(lp_stage, 20.0, tilts, N), tilts)
    n_ra, n_tt, n_pl = (12, 12, 6) if tilts else (10, 7, 4)
    assert counts.get("mixed", 0) == 0
    assert counts["rotational-axial"] == n_ra
    assert counts["translational-tilting"] == 2 * n_tt
    assert counts.get("planet", 0) == n_pl * (N - 3)
    assert sum(counts.values()) == per * (N + 3)
    if N > 3:
        assert groups[("planet", N - 3)] == n_pl or N - 3 == 1 and groups[("planet", 1)] == n_pl


def test_unequal_spacing_breaks_the_structure(lp_stage):
    """Control: planet 1 moved off equal spacing; the same classification finds modes of no
    type and the pairs split."""
    st = stage3d(lp_stage, 20.0, True, 4, positions=(0.0, 100.0, 180.0, 270.0))
    counts, _ = _types(st, True)
    assert counts.get("mixed", 0) > 10
    assert counts.get("translational-tilting", 0) < 24


# ------------------------------------------------------------------ description
def test_description_fields_and_refusals(tmp_path):
    text = (EXAMPLES / "lin_parker_1999.toml").read_text()
    anchor = "mesh_damping_ratio = 0.0\n"
    for extra, field in (("helix_angle_deg = 45.0\nsun_hand = \"left\"\n",
                          "planetary[0].helix_angle_deg"),
                         ("helix_angle_deg = 10.0\n", "planetary[0].sun_hand"),
                         ("helix_angle_deg = 10.0\nsun_hand = \"up\"\n", "planetary[0].sun_hand")):
        p = tmp_path / "bad.toml"
        p.write_text(text.replace(anchor, anchor + extra, 1))
        with pytest.raises(DescriptionError) as e:
            load_gearbox(p)
        assert str(e.value).startswith(field)
    p = tmp_path / "ok.toml"
    p.write_text(text.replace(anchor, anchor + "helix_angle_deg = 10.0\nsun_hand = \"left\"\n",
                              1))
    st = load_gearbox(p).planetary[0]
    assert st.is_helical and stage_hands(st) == {"sun": -1, "planet": 1, "ring": 1}
    with pytest.raises(ValueError, match=r"planetary\[0\]\.helix_angle_deg"):
        lumped_planetary(st)  # the planar model refuses a helical stage
    with pytest.raises(ValueError, match=r"planetary\[0\]\.carrier\.axial_stiffness"):
        helical_planetary(st)  # no thrust support given


def test_grc_helical_example_loads_and_round_trips():
    from models.description.loading import gearbox_from_dict
    from models.description.schema import gearbox_to_dict

    gb = load_gearbox(EXAMPLES / "grc_750kw_helical.toml")
    st = gb.planetary[0]
    assert st.helix_angle_deg == 7.5 and st.sun_hand == "left"
    assert [g.helix_angle_deg for g in gb.gears] == [14.0] * 4
    assert math.isclose(st.module * math.cos(math.radians(7.5)), 0.010, rel_tol=1e-12)
    assert gearbox_from_dict(gearbox_to_dict(gb)) == gb


# ------------------------------------------------------------------ periodic model
def _hill_vs_mean(lp_stage, eps_beta):
    """Largest relative distance (-) of the Floquet exponents of the stage's periodic model
    (sinusoidal laws, variation 0.3, sliced over the face) from the mean system's
    eigenvalues; the face width sets the overlap ratio ``b sin(beta) / (pi m_n)``."""
    from floquet import PeriodicSystem, hill

    beta = 20.0
    m_n = lp_stage.module * math.cos(math.radians(beta))
    b = eps_beta * math.pi * m_n / math.sin(math.radians(beta))
    law = rep(lp_stage.sun_mesh, model="sinusoidal", variation=0.3)
    st = rep(stage3d(lp_stage, beta, tilts=True), face_width=b, sun_mesh=law,
             ring_mesh=rep(lp_stage.ring_mesh, model="sinusoidal", variation=0.3),
             mesh_damping_ratio=0.02,
             carrier=rep(stage3d(lp_stage, beta).carrier, torsional_stiffness=1e6))
    ltp = helical_planetary_ltp(st, 900.0)
    res = hill(PeriodicSystem.from_harmonics(ltp.M, ltp.C, ltp.K_harmonics(2), ltp.period),
               harmonics=4)
    n = ltp.n
    a = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-np.linalg.solve(ltp.M, ltp.K_mean), -np.linalg.solve(ltp.M, ltp.C)]])
    lam = np.linalg.eigvals(a)
    lam = lam[lam.imag > 0]
    ex = np.asarray(res.exponents)
    ex = ex[ex.imag > 0]
    w = 2 * math.pi / ltp.period
    # each mean eigenvalue against the nearest exponent folded by multiples of the mesh
    # frequency (the Hill basis picks one representative of each family)
    folds = ex[:, None] + 1j * w * np.arange(-3, 4)[None, :]
    return max(float(np.min(np.abs(folds - v)) / abs(v)) for v in lam)


def test_integer_overlap_ratio_removes_the_parametric_excitation(lp_stage):
    """At an integer overlap ratio the sliced mesh stiffness is constant (the classic
    result): the helical stage's Floquet exponents are the mean system's eigenvalues to
    round-off (limit 1e-9).  Control: overlap ratio 0.5 (variation kept at 2 / pi of the
    spur one) moves them by more than 1e-5."""
    assert _hill_vs_mean(lp_stage, 1.0) < 1e-9
    assert _hill_vs_mean(lp_stage, 0.5) > 1e-5


def test_shipped_helical_lin_parker_example_has_the_proved_structure():
    """models/examples/lin_parker_helical.toml (N = 4): 12 rotational-axial, 12 pairs of
    translational-tilting and 6 planet modes, none mixed (the structure test above is its
    control's reference)."""
    from models.core.planetary_helical_modes import helical_planetary_modes

    st = load_gearbox(EXAMPLES / "lin_parker_helical.toml").planetary[0]
    r = helical_planetary_modes(st, rtol=1e-6)
    counts = Counter(r.mode_types)
    assert counts == {"rotational-axial": 12, "translational-tilting": 24, "planet": 6}

"""The loaded flanks of a planetary stage: Lin & Parker's lines of action are the sun-driving
pair; with the carrier (or the ring) driving, the other flank of every tooth carries the load.

Physics checked on the GRC's stage (carrier driven by the rotor, ring held, sun output: a speed
increaser) under its rated torque, stand-alone: every static mesh deflection is a compression
of the closed-form size ``F / k`` (``F = T_c / (N (r_bs + r_br))`` from the carrier's moment
balance, the planet's giving ``F_s = F_r``), and every pin pushes its planet forward with the
free-body closed form of the two mesh forces along the loaded flanks' lines. Each check has a
negative control (the sun-driving rows on the same stage). The sun-driven stages keep their
matrices bit for bit (rows equal to the module docstring's formula exactly).
"""

from __future__ import annotations

import dataclasses
import math
from importlib.resources import files

import numpy as np
import pytest

from models.bearings.planet import planet_bearing_load
from models.core.planetary import (
    planetary_matrices,
    planetary_modes,
    planetary_springs,
)
from models.core.planetary_helical import helical_matrices, helical_planetary, helical_springs
from models.core.planetary_ltp import planetary_ltp
from models.core.planetary_transducer import transfer, window, window_coefficients
from models.description.loading import load_gearbox
from models.gears.planetary_phasing import planetary_mesh_geometry
from validation.amm.planetary_simulate import planetary_load_case
from validation.spectrum.planetary import transducer_window

EXAMPLES = files("models") / "examples"


@pytest.fixture(scope="module")
def grc():
    return load_gearbox(str(EXAMPLES / "grc_750kw.toml"))


@pytest.fixture(scope="module")
def grc_case(grc):
    return planetary_load_case(grc)


def _static(p, force):
    """Static solution of the lumped model ``p`` (mean stiffness) and its springs."""
    _, k, _, _ = planetary_matrices(p)
    return np.linalg.lstsq(k, force, rcond=None)[0], planetary_springs(p)


def _closed_form(case, stage):
    """Mesh force ``F`` (N) of each planet's two meshes and the pin force on a planet in its
    radial / tangential axes (N) from the carrier's torque and the flank geometry."""
    geo = planetary_mesh_geometry(stage, case.input_member == "sun")
    r = case.model.radii
    t_c = case.force[2] * geo.centre_distance  # the carrier's input torque (N m)
    n = case.planet_count
    f = t_c / (n * (r["sun"] + r["ring"]))
    # the planet's free body: pin force = -(sun mesh force + ring mesh force) on it; on the
    # loaded (sun-driven) flanks the two act along -t(psi + alpha_s) and -t(psi - alpha_r)
    sa, ca, sr, cr = (math.sin(geo.alpha_sun), math.cos(geo.alpha_sun),
                      math.sin(geo.alpha_ring), math.cos(geo.alpha_ring))
    pin = f * np.array([sr - sa, ca + cr])
    return f, pin, t_c / (n * geo.centre_distance)


def _on_planet(s, q):
    """Force (N) of spring ``s`` on its planet, radial / tangential: ``-k d`` times the row's
    planet entries."""
    z = 9 + 3 * s.planet
    return -s.stiffness * (s.row @ q) * s.row[z:z + 2]


def _deflections_and_pins(p, force, mesh_forces=False):
    q, springs = _static(p, force)
    meshes = {(s.kind, s.planet): s.row @ q for s in springs if s.kind.endswith("mesh")}
    pins = np.array([sum(_on_planet(s, q) for s in springs
                         if s.kind == "bearing" and s.planet == j)
                     for j in range(p.planet_count)])
    if mesh_forces:
        return {(s.kind, s.planet): _on_planet(s, q) for s in springs
                if s.kind.endswith("mesh")}, pins
    return meshes, pins


def test_grc_stage_is_carrier_driven_on_the_other_flanks(grc_case):
    assert grc_case.input_member == "carrier"
    assert grc_case.model.params.flank == -1


def test_carrier_driven_static_mesh_deflections_are_compressions_of_the_closed_form(
        grc, grc_case):
    p = grc_case.model.params
    f, _, _ = _closed_form(grc_case, grc.planetary[0])
    meshes, _ = _deflections_and_pins(p, grc_case.force)
    for (kind, j), d in meshes.items():
        k = p.k_sun_mesh if kind == "sun_mesh" else p.k_ring_mesh
        # equally spaced, symmetric load: the central members stay centred, d = F / k exactly
        assert d > 0, (kind, j, d)
        assert d == pytest.approx(f / k, rel=1e-9), (kind, j)
    # the model the chain and the simulations use: the same rows
    w = grc_case.model.W
    q = np.linalg.lstsq(grc_case.model.K_mean, grc_case.force, rcond=None)[0]
    assert np.all(w @ q > 0)
    # negative control: Lin & Parker's sun-driving rows on the same stage: tension
    bad, _ = _deflections_and_pins(dataclasses.replace(p, flank=1), grc_case.force)
    assert all(d < 0 for d in bad.values())


def _flank_b_mesh_forces(case, stage, f):
    """The closed-form forces (N, radial / tangential) of the sun and ring meshes on a planet
    when the planet drives the sun: along -t(psi + alpha_s) and -t(psi - alpha_r), with
    ``t(b) = (-sin b, cos b)`` and ``t(psi + a) = cos a e_t(psi) - sin a e_r(psi)``."""
    geo = planetary_mesh_geometry(stage, case.input_member == "sun")
    sa, ca, sr, cr = (math.sin(geo.alpha_sun), math.cos(geo.alpha_sun),
                      math.sin(geo.alpha_ring), math.cos(geo.alpha_ring))
    return f * np.array([sa, -ca]), f * np.array([-sr, -cr])


def test_carrier_driven_pin_force_is_the_free_body_of_the_two_mesh_forces(grc, grc_case):
    p = grc_case.model.params
    st = grc.planetary[0]
    f, pin, tangential = _closed_form(grc_case, st)
    assert pin[1] == pytest.approx(tangential, rel=1e-12)  # geometry: a (cos + cos) = r_bs + r_br
    sun_f, ring_f = _flank_b_mesh_forces(grc_case, st, f)
    np.testing.assert_allclose(-(sun_f + ring_f), pin, rtol=0, atol=1e-14 * f)
    forces, pins = _deflections_and_pins(p, grc_case.force, mesh_forces=True)
    for j in range(p.planet_count):
        # the carrier pushes each planet forward (+eta): it drives
        assert pins[j][1] > 0
        assert np.allclose(pins[j], pin, rtol=0, atol=1e-9 * f), (j, pins[j], pin)
        assert np.allclose(forces["sun_mesh", j], sun_f, rtol=0, atol=1e-9 * f), j
        assert np.allclose(forces["ring_mesh", j], ring_f, rtol=0, atol=1e-9 * f), j
    # negative control: the sun-driving rows (in tension here) put each mesh force on the
    # other line (2 F sin(alpha) off radially); their pin force (the carrier's balance, and
    # alpha_s = alpha_r on the GRC) happens to be the same, so the mesh forces are the control
    bad_f, _ = _deflections_and_pins(dataclasses.replace(p, flank=1), grc_case.force,
                                     mesh_forces=True)
    assert np.max(np.abs(bad_f["sun_mesh", 0] - sun_f)) > 0.5 * f
    assert np.max(np.abs(bad_f["ring_mesh", 0] - ring_f)) > 0.5 * f


@pytest.mark.parametrize("example", ["planetary_transducer", "lin_parker_1999"])
def test_sun_driven_stage_keeps_lin_and_parkers_rows_exactly(example):
    """The module docstring's rows, written out here, equal the model's bit for bit."""
    gb = load_gearbox(str(EXAMPLES / f"{example}.toml"))
    case = planetary_load_case(gb)
    assert case.input_member == "sun"
    p = case.model.params
    assert p.flank == 1
    n, big_n = p.size, p.planet_count
    w = np.zeros((2 * big_n, n))
    for j, psi in enumerate(p.psi):
        z = 9 + 3 * j
        a = psi - p.alpha_s
        w[j, 6:9] = (-math.sin(a), math.cos(a), 1.0)
        w[j, z:z + 3] = (-math.sin(p.alpha_s), -math.cos(p.alpha_s), 1.0)
        a = psi + p.alpha_r
        w[big_n + j, 3:6] = (-math.sin(a), math.cos(a), 1.0)
        w[big_n + j, z:z + 3] = (math.sin(p.alpha_r), -math.cos(p.alpha_r), -1.0)
    np.testing.assert_array_equal(case.model.W, w)
    # the pins hold the planets back (the carrier is driven): the flank-A free body
    f, _, _ = _closed_form(case, gb.planetary[0])
    _, pins = _deflections_and_pins(p, case.force)
    if f:
        assert np.all(pins[:, 1] < 0)
    # negative control: the other flanks' rows are not these
    flipped = dataclasses.replace(p, flank=-1)
    rows = np.array([s.row for s in planetary_springs(flipped) if s.kind.endswith("mesh")])
    assert np.max(np.abs(rows - np.vstack([w[j::big_n] for j in range(big_n)]))) > 0.5


def test_equally_spaced_mirror_image_has_the_same_frequencies(grc_case):
    """The other flanks are the mirror image of the stage: equal frequencies (eigh round-off,
    condition ~1e6 here); control: one planet 10 deg off breaks the mirror symmetry."""
    p = grc_case.model.params
    f_b = planetary_modes(p).frequencies
    f_a = planetary_modes(dataclasses.replace(p, flank=1)).frequencies
    assert np.allclose(f_a, f_b, rtol=1e-9, atol=1e-6)
    psi = list(p.psi)
    psi[1] += math.radians(10)
    u = dataclasses.replace(p, psi=tuple(psi))
    f_ub = planetary_modes(u).frequencies
    f_ua = planetary_modes(dataclasses.replace(u, flank=1)).frequencies
    assert np.max(np.abs(f_ua - f_ub) / np.maximum(f_ub, 1.0)) > 1e-4


def test_flank_is_plus_or_minus_one(grc_case):
    with pytest.raises(ValueError, match="flank"):
        dataclasses.replace(grc_case.model.params, flank=0)


def _sun_thrust_ratio(stage, sun_drives, torques, flip_axial=False):
    """Axial over tangential mesh force on the sun (static, mean stiffness) of the helical
    stage under ``torques`` (generalized forces on u_c, u_s)."""
    hp = helical_planetary(stage, sun_drives)
    springs = helical_springs(hp)
    n, np_ = hp.size, hp.planar.size
    rows = []
    for s in springs:
        r = s.row.copy()
        if flip_axial and s.kind.endswith("mesh"):
            r[np_:] *= -1.0
        rows.append((s.stiffness, r))
    k = sum(st * np.outer(r, r) for st, r in rows)
    force = np.zeros(n)
    force[2], force[8] = torques
    q = np.linalg.lstsq(k, force, rcond=None)[0]
    z_s = hp.index(2)
    mesh = [(st, r) for (st, r), s in zip(rows, springs, strict=True)
            if s.kind.endswith("mesh")]
    axial = -sum(st * (r @ q) * r[z_s] for st, r in mesh)
    tang = -sum(st * (r @ q) * r[8] for st, r in mesh)
    return axial / tang, math.tan(hp.beta_b)


def test_helical_sun_thrust_reverses_with_its_torque_on_the_other_flanks():
    """A helical tooth's normal force has the axial component tan(beta_b) times its
    tangential one with a sign fixed by the hand: reversing the sun's torque (carrier driven
    instead of sun driven) reverses its thrust, the ratio stays. Control: the other flanks'
    transverse rows with the sun-driving axial components keep the thrust (ratio flips)."""
    gb = load_gearbox(str(EXAMPLES / "grc_750kw_helical.toml"))
    st = gb.planetary[0]
    # stand-alone: the sun and carrier held axially by 1e9 N/m (on shafts in the example)
    st = dataclasses.replace(st, sun=dataclasses.replace(st.sun, axial_stiffness=1e9),
                             carrier=dataclasses.replace(st.carrier, axial_stiffness=1e9))
    geo = planetary_mesh_geometry(dataclasses.replace(st, helix_angle_deg=None), True)
    r_bs = st.module * st.sun.teeth * math.cos(math.radians(st.pressure_angle_deg)) / 2
    ratio_r = 1 + st.ring.teeth / st.sun.teeth
    t_s = 1000.0  # N m on the sun; the carrier reacts (ring held)
    sun_driven = (-t_s * ratio_r / geo.centre_distance, t_s / r_bs)
    carrier_driven = (t_s * ratio_r / geo.centre_distance, -t_s / r_bs)
    ra, tb = _sun_thrust_ratio(st, True, sun_driven)
    rb, _ = _sun_thrust_ratio(st, False, carrier_driven)
    assert abs(ra) == pytest.approx(tb, rel=1e-6)
    assert rb == pytest.approx(ra, rel=1e-6)
    bad, _ = _sun_thrust_ratio(st, False, carrier_driven, flip_axial=True)
    assert bad == pytest.approx(-ra, rel=1e-3)


def test_carrier_driven_rolling_planet_bearing_load_is_the_static_solution():
    """The rolling planet bearing's static load (models.bearings.planet) on the other flanks
    is the loaded stage's own static bearing force (carrier held still: no centrifugal
    load). Control: the sun-driving load direction is 2 F (cos a_s + cos a_r) off."""
    gb = load_gearbox(str(EXAMPLES / "lin_parker_rolling_planets.toml"))
    st = gb.planetary[0]
    t_s = 20.0  # N m on the sun, as a load: the carrier drives
    model = planetary_ltp(st, 1000.0, sun_drives=False, sun_torque=t_s)
    p = model.params
    assert p.flank == -1
    geo = planetary_mesh_geometry(st, False)
    force = np.zeros(p.size)
    force[8] = -t_s / model.radii["sun"]
    force[2] = t_s * (1 + st.ring.teeth / st.sun.teeth) / geo.centre_distance
    _, pins = _deflections_and_pins(p, force)
    ld = planet_bearing_load(st, t_s, 0.0, sun_drives=False)
    assert ld.resultant[1] < 0  # the meshes hold the planet back, the pin pushes it
    for j in range(p.planet_count):
        np.testing.assert_allclose(-pins[j], ld.resultant, rtol=0, atol=1e-9 * ld.magnitude)
    old = planet_bearing_load(st, t_s, 0.0, sun_drives=True)
    assert np.max(np.abs(-pins[0] - old.resultant)) > 1.9 * ld.mesh_force


def _exudyn_map(h):
    """Stacked Exudyn node coordinates (x, y, phi per body, h.body_names' order) of Lin &
    Parker's carrier-frame coordinates at t = 0 (the frames coincide)."""
    n_lp = 9 + 3 * h.planet_count
    t = np.zeros((3 * len(h.body_names), n_lp))
    for i, name in enumerate(h.body_names):
        if name.startswith("planet"):
            j = int(name[6:])
            z, ps = 9 + 3 * j, h.psi[j]
            t[3 * i, z:z + 2] = (math.cos(ps), -math.sin(ps))
            t[3 * i + 1, z:z + 2] = (math.sin(ps), math.cos(ps))
            t[3 * i + 2, z + 2] = 1.0 / h.radii["planet"]
        else:
            z = 3 * ("carrier", "ring", "sun").index(name)
            t[3 * i, z], t[3 * i + 1, z + 1] = 1.0, 1.0
            t[3 * i + 2, z + 2] = 1.0 / h.radii[name]
    return t


def _exudyn_stage(gb, sun_drives):
    exu = pytest.importorskip("exudyn")
    from models.exudyn.planetary import build_exudyn_planetary, planetary_kinematics_input

    kin = dataclasses.replace(planetary_kinematics_input(gb), sun_drives=sun_drives)
    mbs = exu.SystemContainer().AddSystem()
    return build_exudyn_planetary(mbs, gb.planetary[0], kin, time_varying=False)


def test_exudyn_stage_compresses_the_carrier_driven_flanks_as_the_lumped_model(grc, grc_case):
    """The fixed-frame Exudyn stage's mesh compressions at t = 0 (geometrically exact; linear
    in the coordinates there) against the lumped rows: the line of action, the angle terms and
    the nominal-motion constants (d = 0 in the rigid motion) of the other flanks. Control: the
    Exudyn stage on the sun-driving flanks disagrees by O(1)."""
    h = _exudyn_stage(grc, False)
    fn = h.info["mesh_function"]
    t0 = _exudyn_map(h)
    w_ex, _ = fn.rows(0.0)
    w = grc_case.model.W
    np.testing.assert_allclose(w_ex @ t0, w, rtol=0, atol=1e-13 * np.abs(w).max())
    rng = np.random.default_rng(0)
    q = 1e-5 * rng.standard_normal(w.shape[1])
    d, _, _, _ = fn.deflections(0.0, t0 @ q, np.zeros(t0.shape[0]))
    np.testing.assert_allclose(d, w @ q, rtol=0, atol=1e-9 * np.abs(w @ q).max())
    d0, _, _, _ = fn.deflections(0.0, np.zeros(t0.shape[0]), np.zeros(t0.shape[0]))
    assert np.max(np.abs(d0)) < 1e-15
    bad = _exudyn_stage(grc, True).info["mesh_function"].rows(0.0)[0] @ t0
    assert np.max(np.abs(bad - w)) > 0.5


@pytest.mark.slow
def test_exudyn_time_response_of_the_carrier_driven_grc_stage(grc):
    """The GRC stage under its rated torque at the operating carrier speed: the Exudyn
    fixed-frame stage (RK67, 64 steps per sample) against the carrier-frame reference over two
    mesh cycles, within the stated limit (ten times the second-order geometric size: 6.5e-3;
    measured 5.7e-4, the h / 2 run 9e-7 from it). Control: the reference on the sun-driving
    rows (mesh damping along them) misses the Exudyn stage (9 times the limit)."""
    pytest.importorskip("exudyn")
    from validation.exudyn_planetary import compare_time_response, rotating_reference_case

    r = compare_time_response(grc, steps_per_sample=64, step_check=False)
    assert r.passed, dict(error=r.error, limit=r.limit)
    ref = rotating_reference_case(grc)
    m = ref.model
    pa = dataclasses.replace(m.params, flank=1)
    n = m.planet_count
    rows = [s for s in planetary_springs(pa) if s.kind.endswith("mesh")]
    w_a = np.array([s.row for s in rows if s.kind == "sun_mesh"]
                   + [s.row for s in rows if s.kind == "ring_mesh"])
    assert w_a.shape[0] == 2 * n
    c_a = m.C - (m.W.T * m.mesh_damping) @ m.W + (w_a.T * m.mesh_damping) @ w_a
    bad_ref = dataclasses.replace(ref, model=dataclasses.replace(m, params=pa, W=w_a, C=c_a))
    bad = compare_time_response(grc, steps_per_sample=64, step_check=False,
                                reference_case=bad_ref)
    assert not bad.passed
    assert bad.error > 5 * bad.limit  # measured 5.9e-2: 9 times


@pytest.mark.parametrize("example", ["grc_750kw", "planetary_transducer"])
@pytest.mark.parametrize("direction", ["radial", "tangential"])
def test_ring_transducer_projects_the_force_the_ring_meshes_put_on_the_ring(example,
                                                                           direction):
    """The transducer's projection g(phi) times the mesh force is the ring's mesh force
    (Newton's third law of the loaded flank's mesh force, from the static solution) along the
    transducer's direction, on either flank pair; its Fourier coefficients are T's (a 4096
    point quadrature of the smooth window: round-off). Control on the GRC: the sun-driving
    window's projection misses (the line psi + alpha_r, not psi - alpha_r)."""
    gb = load_gearbox(str(EXAMPLES / f"{example}.toml"))
    case = planetary_load_case(gb)
    p = case.model.params
    tw = transducer_window(gb.planetary[0], case, angle_deg=0.0, width_deg=180.0,
                           direction=direction)
    assert tw.flank == p.flank
    q, springs = _static(p, case.force)
    ring = [s for s in springs if s.kind == "ring_mesh"]
    full, wrong = (dataclasses.replace(tw, width=2 * math.pi, flank=fl) for fl in (p.flank, 1))
    miss = 0.0
    for theta in np.radians([10.0, 37.0, 200.0]):  # no planet opposite (the window's zero)
        e = (np.array([math.cos(theta), math.sin(theta)]) if direction == "radial"
             else np.array([-math.sin(theta), math.cos(theta)]))
        for s in ring:
            f = s.stiffness * (s.row @ q)
            on_ring = -f * s.row[3:5]
            phi = p.psi[s.planet] - theta
            g = float(transfer(phi, full) / window(phi, 2 * math.pi))
            assert g * f == pytest.approx(on_ring @ e, rel=1e-12, abs=1e-12 * abs(f))
            g_a = float(transfer(phi, wrong) / window(phi, 2 * math.pi))
            miss = max(miss, abs(g_a * f - on_ring @ e) / abs(f))
    if p.flank == -1:  # 2 |cos(phi)| sin(alpha_r) radially, 2 |sin(phi)| sin(alpha_r) across
        assert miss > 0.5 * math.sin(p.alpha_r)
    phi = np.linspace(-np.pi, np.pi, 4096, endpoint=False)
    m = np.arange(-6, 7)
    c = np.array([np.mean(transfer(phi, tw) * np.exp(-1j * k * phi)) for k in m])
    np.testing.assert_allclose(window_coefficients(m, tw), c, rtol=0, atol=1e-12)


def test_helical_other_flanks_are_the_mirror_image_of_the_opposite_hand():
    """Reflecting the helical stage about the plane of planet 0's radius and the axis (y ->
    -y) maps its other flanks with hand h onto the sun-driving flanks with hand -h and the
    planets at -psi: every mesh row and the whole stiffness matrix satisfy W_B = W_A' M and
    K_B = M K_A' M (M: y, u, eta, the tilts about x and about the planets' radii change sign),
    to round-off. Control: the other flanks' transverse rows with the sun-driving axial
    components (the thrust not reversed) break it by O(sin beta_b)."""
    gb = load_gearbox(str(EXAMPLES / "grc_750kw_helical.toml"))
    st = gb.planetary[0]
    st = dataclasses.replace(st, sun=dataclasses.replace(st.sun, axial_stiffness=1e9),
                             carrier=dataclasses.replace(st.carrier, axial_stiffness=1e9))
    hb = helical_planetary(st, False)
    assert hb.planar.flank == -1 and hb.tilts
    ha = dataclasses.replace(hb, planar=dataclasses.replace(hb.planar, flank=1,
                                                            psi=tuple(-v for v in hb.planar.psi)),
                             hands={k: -v for k, v in hb.hands.items()})
    sign = np.ones(hb.size)
    sign[1:hb.planar.size:3] = -1.0  # y of the central members, eta of the planets
    sign[2:hb.planar.size:3] = -1.0  # u
    for b in range(3 + hb.planet_count):
        sign[hb.index(b) + 1] = -1.0  # tilt about x (central) / about the radius (planets)
    mesh_b = np.array([s.row for s in helical_springs(hb) if s.kind.endswith("mesh")])
    mesh_a = np.array([s.row for s in helical_springs(ha) if s.kind.endswith("mesh")])
    np.testing.assert_allclose(mesh_b, mesh_a * sign, rtol=0, atol=1e-14)
    kb, ka = helical_matrices(hb)[1], helical_matrices(ha)[1]
    np.testing.assert_allclose(kb, sign[:, None] * ka * sign[None, :], rtol=0,
                               atol=1e-12 * np.abs(kb).max())
    bad = mesh_b.copy()
    bad[:, hb.planar.size:] *= -1.0
    assert np.max(np.abs(bad - mesh_a * sign)) > 0.5 * math.sin(hb.beta_b)

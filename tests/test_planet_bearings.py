"""Rolling-element planet bearings: the load turns with the carrier (models.bearings.planet).

Closed forms checked:

- kinematics from the race radii (pure rolling, pin at rest, planet turning at f_p):
  R_i = (D - d cos a) / 2, R_o = (D + d cos a) / 2; the element centre moves at half the outer
  contact point's speed, so the cage turns at f_p R_o / D over the pin; an element spins at
  2 f_cage R_i / d relative to the cage (it rolls on the pin);
- the static planet load against the lumped model's static solution (another method: the
  stiffness matrix solved under the sun torque and the centrifugal forces);
- the mean Hertz stiffness against the continuous (many-element) limit without clearance:
  with Q = K delta^n and delta_r the approach along the load, W = K delta_r^n Z I_(n+1) /
  (2 pi), k_along = n W / delta_r and k_across = k_along / n (I_m = int cos^m over the
  loaded half, sqrt(pi) Gamma((m+1)/2) / Gamma(m/2 + 1));
- the stage's planet modes (central members at rest) against the planet's own 3 x 3
  eigenproblem with the bearing's 2 x 2 (Lin & Parker's planet modes).
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from scipy.linalg import eigh
from scipy.special import gamma

from models.bearings import hertz_law, stiffness_over_cage_angle
from models.bearings.planet import (
    planet_bearing_frequencies,
    planet_bearing_load,
    planet_bearing_operating,
    planet_bearing_stiffness,
)
from models.core.planetary import lumped_planetary, planetary_modes, planetary_springs
from models.core.planetary_ltp import planetary_ltp, planetary_ltp_of
from models.description.errors import DescriptionError
from models.description.loading import gearbox_from_dict, load_gearbox
from models.description.schema import gearbox_to_dict
from models.description.writing import dumps_gearbox
from models.gears.planetary_phasing import planetary_mesh_geometry
from validation.amm.planetary_simulate import planetary_load_case
from validation.cli.main import main

EXAMPLE = "models/examples/lin_parker_rolling_planets.toml"
SPRING = "models/examples/lin_parker_1999.toml"


@pytest.fixture(scope="module")
def gb():
    return load_gearbox(EXAMPLE)


def _with_rolling(gb, **fields):
    st = gb.planetary[0]
    rolling = dataclasses.replace(st.planet.rolling, **fields)
    stage = dataclasses.replace(st, planet=dataclasses.replace(st.planet, rolling=rolling))
    return dataclasses.replace(gb, planetary=(stage,))


# ------------------------------------------------------------------ kinematics
def test_frequencies_follow_the_race_radii_with_the_pin_at_rest():
    z, d, big_d, alpha, fp, fc = 14, 8e-3, 50e-3, 12.0, 9.9837, 3.6111
    rolling = load_gearbox(EXAMPLE).planetary[0].planet.rolling
    rolling = dataclasses.replace(rolling, elements=z, element_diameter=d, pitch_diameter=big_d,
                                  contact_angle_deg=alpha)
    fr = planet_bearing_frequencies(rolling, -fp, fc)  # the sign of the spin is dropped
    ca = math.cos(math.radians(alpha))
    r_in, r_out = (big_d - d * ca) / 2, (big_d + d * ca) / 2
    cage = fp * r_out / big_d  # element centre at half the outer contact speed
    spin = 2 * cage * r_in / d  # rolling on the pin: spin * d / 2 = cage * R_i
    assert fr.cage_hz == pytest.approx(cage, rel=1e-14)
    assert fr.compliance_hz == pytest.approx(z * cage, rel=1e-14)  # past the pin's load zone
    assert fr.inner_defect_hz == pytest.approx(z * cage, rel=1e-14)
    assert fr.outer_defect_hz == pytest.approx(z * (fp - cage), rel=1e-14)
    assert fr.outer_modulation_hz == pytest.approx(fp, rel=1e-14)
    assert fr.element_defect_hz == pytest.approx(2 * spin, rel=1e-12)
    assert fr.element_modulation_hz == pytest.approx(cage, rel=1e-14)
    lo, hi = fr.fixed_frame()["compliance_hz"]
    assert (lo, hi) == pytest.approx((z * cage - fc, z * cage + fc), rel=1e-14)
    # negative control: the shaft-bearing habit (outer ring fixed, BPFO with the planet's
    # spin as the shaft speed) puts the varying compliance at the wrong frequency
    r = d / big_d * ca
    bpfo_habit = z * fp * (1 - r) / 2
    assert abs(bpfo_habit / fr.compliance_hz - 1) > 0.2


# ------------------------------------------------------------------ static load
def _static_bearing_force(gb, centrifugal=True):
    """Per planet, the force (radial, tangential) the meshes and the centrifugal load put on
    the planet, from the lumped model's static solution with the spring-damper bearing."""
    st = gb.planetary[0]
    spring = dataclasses.replace(st, planet=dataclasses.replace(st.planet, rolling=None))
    op = planet_bearing_operating(gb, 0)
    model = planetary_ltp(spring, 339.4)
    f = model.torque_load(op["sun_torque"])
    a = planetary_mesh_geometry(st, True).centre_distance  # planet centre radius
    if centrifugal:
        for j in range(st.planet.count):
            f[9 + 3 * j] += st.planet.mass * a * op["carrier_speed"] ** 2
    q = np.linalg.lstsq(model.K_mean, f, rcond=None)[0]
    rows = [s for s in planetary_springs(model.params) if s.kind == "bearing"]
    k = st.planet.bearing_stiffness
    d = np.array([[rows[2 * j].row @ q, rows[2 * j + 1].row @ q]
                  for j in range(st.planet.count)])
    return -k * d  # the bearing pushes the planet with +k d: the planet's load is -k d


def test_static_planet_load_is_the_static_solution_of_the_stage(gb):
    st = gb.planetary[0]
    op = planet_bearing_operating(gb, 0)
    ld = planet_bearing_load(st, op["sun_torque"], op["carrier_speed"])
    solved = _static_bearing_force(gb)
    for j in range(st.planet.count):
        assert np.allclose(solved[j], ld.resultant, rtol=1e-9, atol=1e-9 * ld.magnitude), j
    # 500 N m on the carrier of a 26/94 stage: sun 500 * 26/120 N m, 4 planets on r_bs
    alpha = math.radians(st.pressure_angle_deg)
    assert op["sun_torque"] == pytest.approx(500 * 26 / 120, rel=1e-14)
    assert ld.mesh_force == pytest.approx(op["sun_torque"] / (4 * 3.25e-3 * 26 / 2
                                                             * math.cos(alpha)), rel=1e-14)
    # negative control: without the centrifugal load the static solution misses it
    bare = _static_bearing_force(gb, centrifugal=False)
    assert np.linalg.norm(bare[0] - ld.resultant) > 1e-3 * ld.magnitude


# ------------------------------------------------------------------ stiffness
def _continuum(n, w, z, k_c):
    i_m = math.sqrt(math.pi) * gamma((n + 2) / 2) / gamma((n + 1) / 2 + 1)
    delta = (2 * math.pi * w / (k_c * z * i_m)) ** (1 / n)
    return n * w / delta, w / delta  # along the load, across it


@pytest.mark.parametrize("kind, extra", [("cylindrical", {"element_length": 0.004}),
                                         ("ball", {})])
def test_mean_stiffness_is_the_summed_element_closed_form_along_and_across_the_load(gb, kind,
                                                                                    extra):
    g = _with_rolling(gb, type=kind, elements=40, element_diameter=3e-3, radial_clearance=0.0,
                      **extra)
    st = g.planetary[0]
    op = planet_bearing_operating(g, 0)
    ld = planet_bearing_load(st, op["sun_torque"], op["carrier_speed"])
    k = planet_bearing_stiffness(st, **op, samples=64)
    law = hertz_law(st.planet.rolling)
    along, across = _continuum(law.exponent, ld.magnitude, 40, law.constant)
    e = ld.resultant / ld.magnitude
    t = np.array([-e[1], e[0]])
    # discreteness of 40 elements: O(Z^-(n+2)) ~ 1e-4 on the approach; limit 2e-3
    assert e @ k @ e == pytest.approx(along, rel=2e-3)
    assert t @ k @ t == pytest.approx(across, rel=2e-3)
    assert abs(e @ k @ t) < 2e-3 * along  # principal axes along and across the load
    # negative control: the load taken radial (a shaft bearing's vertical load habit) swaps
    # the planet's radial and tangential stiffness
    wrong = stiffness_over_cage_angle((ld.magnitude, 0.0), 40, law.constant, law.exponent,
                                      samples=64).mean
    assert abs(wrong[1, 1] / k[1, 1] - 1) > 0.05


def test_example_is_anisotropic_and_its_planet_modes_follow_the_bearing(gb):
    st = gb.planetary[0]
    op = planet_bearing_operating(gb, 0)
    p = lumped_planetary(st, **op)
    kb = np.asarray(p.k_bearing_matrix)
    assert kb[1, 1] > 2 * kb[0, 0]  # stiffer along the (mostly tangential) load
    # the stage's bearing springs sum to the 2 x 2 in each planet's radial / tangential axes
    rows = [s for s in planetary_springs(p) if s.kind == "bearing" and s.planet == 1]
    z = 9 + 3
    ksum = sum(s.stiffness * np.outer(s.row[z:z + 2], s.row[z:z + 2]) for s in rows)
    assert np.allclose(ksum, kb, rtol=1e-12)
    res = planetary_modes(p)
    planet = res.of_type("planet")
    assert len(planet) == 3

    def own(kbear):
        # the planet's own 3 x 3 (zeta, eta, u) with the carrier and central members at rest
        k3 = np.zeros((3, 3))
        k3[:2, :2] = kbear
        ss, cs, sr, cr = (math.sin(p.alpha_s), math.cos(p.alpha_s), math.sin(p.alpha_r),
                          math.cos(p.alpha_r))
        k3 += p.k_sun_mesh * np.outer((-ss, -cs, 1), (-ss, -cs, 1))
        k3 += p.k_ring_mesh * np.outer((sr, -cr, -1), (sr, -cr, -1))
        m3 = np.diag([p.mass[3], p.mass[3], p.inertia_r2[3]])
        return np.sqrt(eigh(k3, m3, eigvals_only=True)) / (2 * math.pi)

    assert np.allclose(planet, own(kb), rtol=1e-9)
    # negative control: the spring constant of the description (1e8 N/m) is not what it uses
    assert np.max(np.abs(planet / own(np.eye(2) * st.planet.bearing_stiffness) - 1)) > 0.01
    # and its cross term matters at the model's precision
    assert np.max(np.abs(planet / own(np.diag(np.diag(kb))) - 1)) > 1e-7


def test_spring_damper_default_unchanged_bit_for_bit():
    g = load_gearbox(SPRING)
    st = g.planetary[0]
    assert planet_bearing_operating(g, 0) == {}
    ref = planetary_modes(st)
    new = planetary_modes(lumped_planetary(st, **planet_bearing_operating(g, 0)))
    assert np.array_equal(ref.frequencies, new.frequencies)
    a = planetary_ltp_of(g, 0)
    b = planetary_ltp(st, a.mesh_frequency_hz, carrier_speed=a.carrier_speed,
                      sun_drives=True, sun_torque=123.0)  # a torque changes nothing here
    assert np.array_equal(a.K0, b.K0) and np.array_equal(a.C, b.C)
    # control: the same stage with the rolling bearing has another K0
    r = planetary_ltp_of(load_gearbox(EXAMPLE), 0)
    assert not np.allclose(r.K0, a.K0)


# ------------------------------------------------------------------ description, info, refusals
def test_rolling_planet_round_trips_and_bad_geometry_is_refused_in_one_line(gb):
    assert load_gearbox(EXAMPLE) == gearbox_from_dict(gearbox_to_dict(gb))
    assert "[planetary.planet.rolling]" in dumps_gearbox(gb)
    d = gearbox_to_dict(gb)
    cases = [("elements", 0, "planetary[0].planet.rolling.elements = 0"),
             ("pitch_diameter", 0.02, "planetary[0].planet.rolling.pitch_diameter = 0.02"),
             ("contact_angle_deg", 95, "planetary[0].planet.rolling.contact_angle_deg = 95"),
             ("defect", {"location": "inner", "depth": 1e-4, "width_deg": 5},
              "planetary[0].planet.rolling.defect")]
    for key, value, start in cases:
        bad = json.loads(json.dumps(d))
        bad["planetary"][0]["planet"]["rolling"][key] = value
        with pytest.raises(DescriptionError) as err:
            gearbox_from_dict(bad)
        assert str(err.value).startswith(start) and "\n" not in str(err.value), key


def test_info_lists_the_planet_bearing_lines_and_a_spring_planet_none(gb, capsys):
    assert main(["info", "--config", EXAMPLE, "--json"]) == 0
    b = json.loads(capsys.readouterr().out)["planetary"][0]["planet_bearing"]
    fp = b["frequencies_hz"]["planet_relative_hz"]
    fc = b["frequencies_hz"]["carrier_hz"]
    r = 8e-3 / 50e-3
    f_sun = 1000 / 60
    assert fp == pytest.approx(26 / 34 * (f_sun - f_sun * 26 / 120), rel=1e-12)  # Willis
    assert fc == pytest.approx(f_sun * 26 / 120, rel=1e-12)
    assert b["frequencies_hz"]["compliance_hz"] == pytest.approx(14 * fp * (1 + r) / 2,
                                                                rel=1e-12)
    assert b["fixed_frame_hz"]["compliance_hz"][1] == pytest.approx(14 * fp * (1 + r) / 2 + fc,
                                                                    rel=1e-12)
    assert "load zone" in b["origins"]["compliance_hz"]
    assert main(["info", "--config", EXAMPLE]) == 0
    out = capsys.readouterr().out
    assert "varying compliance Z f_cage" in out and "in the load zone always" in out
    assert main(["info", "--config", SPRING, "--json"]) == 0  # control: no rolling planet
    assert "planet_bearing" not in json.loads(capsys.readouterr().out)["planetary"][0]


def test_no_load_is_refused_naming_the_field_and_info_says_undetermined(gb, tmp_path, capsys):
    g = dataclasses.replace(gb, load=dataclasses.replace(gb.load, torque=0.0))
    st = g.planetary[0]
    with pytest.raises(ValueError, match=r"planetary\[0\]\.planet\.rolling: static planet "
                                         r"load 0 N"):
        lumped_planetary(st, sun_torque=0.0, carrier_speed=0.0)
    with pytest.raises(ValueError, match=r"planetary\[0\]\.planet\.rolling: no static"):
        lumped_planetary(st)
    # the centrifugal load alone is a load: no refusal at speed
    assert lumped_planetary(st, sun_torque=0.0, carrier_speed=50.0).k_bearing_matrix
    p = tmp_path / "idle.toml"
    g0 = dataclasses.replace(g, operating=dataclasses.replace(g.operating, speed_rpm=0.0))
    p.write_text(dumps_gearbox(g0))
    assert main(["info", "--config", str(p), "--json"]) == 0
    b = json.loads(capsys.readouterr().out)["planetary"][0]["planet_bearing"]
    assert b["stiffness_note"].startswith("undetermined")
    assert all(v is None for row in b["stiffness_n_per_m"] for v in row)  # NaN as null


def test_every_command_s_stage_has_the_same_planet_bearing_and_exudyn_refuses(gb, capsys):
    case = planetary_load_case(gb)  # spectrum and simulate
    ref = planetary_ltp_of(gb, 0)  # floquet
    assert np.array_equal(case.model.K0, ref.K0)
    modes = planetary_modes(lumped_planetary(gb.planetary[0], **planet_bearing_operating(gb)))
    assert np.allclose(modes.frequencies, planetary_modes(ref.params).frequencies, rtol=1e-12)
    spring = load_gearbox(SPRING)  # control: the spring-damper stage differs
    assert not np.allclose(planetary_load_case(spring).model.K0, case.model.K0)
    assert main(["modes", "--config", EXAMPLE, "--model", "exudyn-modal"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "lp99.planet.rolling: a rolling planet bearing" in err


def test_fixed_transducer_sees_the_carrier_frame_line_beside_the_carrier_rotation(gb):
    # a force fixed in direction in the carrier frame, its magnitude varying at the compliance
    # frequency, turned by the carrier: the housing's x component by FFT (5 s: 0.2 Hz bins,
    # every line on a bin, no window needed)
    st = gb.planetary[0]
    fr = planet_bearing_frequencies(st.planet.rolling, 10.0, 3.0)  # f_p 10 Hz, carrier 3 Hz
    assert fr.compliance_hz == pytest.approx(81.2, rel=1e-12)
    fs, n = 1024, 5 * 1024
    t = np.arange(n) / fs
    mag = 1 + 0.3 * np.cos(2 * np.pi * fr.compliance_hz * t)
    spec = np.abs(np.fft.rfft(mag * np.cos(2 * np.pi * fr.carrier_hz * t + 0.4))) * 2 / n
    freq = np.fft.rfftfreq(n, 1 / fs)

    def at(f):
        return spec[int(np.argmin(np.abs(freq - f)))]

    lo, hi = fr.fixed_frame()["compliance_hz"]
    assert (lo, hi) == pytest.approx((78.2, 84.2), rel=1e-12)
    assert at(lo) == pytest.approx(0.15, rel=1e-9) and at(hi) == pytest.approx(0.15, rel=1e-9)
    assert at(fr.carrier_hz) == pytest.approx(1.0, rel=1e-9)
    # negative control: nothing at the carrier-frame frequency itself
    assert at(fr.compliance_hz) < 1e-9

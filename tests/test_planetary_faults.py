"""Tooth faults on the sun, a planet or the ring of a planetary stage and the lines they put
at the ring transducer (models/gears/planetary_faults.py, validation/spectrum/planetary_faulted.py).

Checks, each against something independent, with a negative control:

- the faulted stiffnesses' Fourier coefficients against quadrature of the stiffness itself
  (control: the pulse's start moved by one mesh cycle);
- the long-period route on the healthy stage over Z_s mesh cycles against the mesh-period
  steady state of validation.spectrum.planetary (a different solver and period; control: a
  missing sun tooth);
- a sun fault (equally spaced identical planets): its lines lie on the lattice
  a f_s + b N f_c (cyclic symmetry: the faulted tooth meets planet n+1 Z_s / N mesh cycles
  after planet n) and include the sun-fault frequency N (f_s - f_c) of Feng & Zuo (2012);
  control: the healthy stage over the same period has nothing off the planet-pass lattice
  above round-off, and a planet fault's lines leave the sun lattice;
- a planet fault: the route's fundamental is f_m / Z_p = |f_p - f_c| (Feng & Zuo), lines
  off the carrier orders appear (control: healthy none);
- a ring fault: all its lines at multiples of the ring-fault frequency N f_c (closed form),
  different from the healthy ones (control: the planet fault puts lines off N f_c).
"""

from __future__ import annotations

import math
from importlib.resources import files

import numpy as np
import pytest

from models.description.errors import DescriptionError
from models.description.loading import gearbox_from_dict, load_gearbox
from models.description.schema import gearbox_to_dict
from models.gears.planetary_faults import (
    fault_pulses,
    faulted_mesh_coefficients,
    faulted_meshes,
    stage_faults,
)
from validation.amm.planetary_simulate import planetary_load_case
from validation.spectrum.planetary import planetary_spectrum
from validation.spectrum.planetary_faulted import faulted_planetary_spectrum

CONFIG = str(files("models") / "examples" / "planetary_transducer.toml")


@pytest.fixture(scope="module")
def gb():
    return load_gearbox(CONFIG)


def _faulted(gb, *faults):
    return gearbox_from_dict(dict(gearbox_to_dict(gb), faults=list(faults)))


@pytest.fixture(scope="module")
def spectra(gb):
    out = {"healthy26": faulted_planetary_spectrum(gb, period_cycles=26)}
    for key, target in (("sun", "stage.sun"), ("planet", "stage.planet[1]"),
                        ("ring", "stage.ring")):
        out[key] = faulted_planetary_spectrum(
            _faulted(gb, {"gear": target, "type": "missing", "tooth": 3}))
    return out


def _strong(sp, rel=1e-9):
    return sp.orders[sp.amplitudes > rel * sp.amplitudes.max()]


# ------------------------------------------------------------------ description
def test_faults_on_planetary_members_read_and_refused(gb):
    g = _faulted(gb, {"gear": "stage.planet[2]", "type": "spall", "tooth": 5,
                      "length": 0.002, "width": 0.01})
    ((f, member, k),) = stage_faults(g)
    assert (f.gear, member, k, f.tooth, f.width) == ("stage.planet[2]", "planet", 2, 5, 0.01)
    cases = [({"gear": "stage.planet[4]", "type": "missing"}, r"^faults\[0\]\.gear = "),
             ({"gear": "stage.sun", "type": "crack", "depth": 1e-3}, r"^faults\[0\]\.type = "),
             ({"gear": "stage.ring", "type": "missing", "tooth": 94}, r"^faults\[0\]\.tooth = "),
             ({"gear": "stage.sun", "type": "spall", "length": 0.002, "width": 0.03},
              r"^faults\[0\]\.width = 0.03"),
             ({"gear": "stage.sun", "type": "missing", "depth": 1.0}, r"^faults\[0\]\.depth")]
    for fault, match in cases:
        with pytest.raises(DescriptionError, match=match):
            _faulted(gb, fault)
    # the index of a later fault is named
    with pytest.raises(DescriptionError, match=r"^faults\[1\]\.tooth = 26"):
        _faulted(gb, {"gear": "stage.sun", "type": "missing"},
                 {"gear": "stage.sun", "type": "missing", "tooth": 26})


def test_faulted_coefficients_match_quadrature(gb):
    g = _faulted(gb, {"gear": "stage.sun", "type": "spall", "tooth": 2, "length": 0.003,
                      "width": 0.012})
    case = planetary_load_case(g)
    L, pulses = fault_pulses(case.model, g.planetary[0], stage_faults(g))
    assert L == 26 and len(pulses) == 4
    n = 60
    c = faulted_mesh_coefficients(case.model, L, pulses, n)
    ns = 2 ** 18
    p = (np.arange(ns) + 0.5) * L / ns

    def sampled(pulse_list, j):
        k = case.model.meshes[j].value(p)
        for pu in pulse_list:
            if pu.mesh == j:
                on = ((p - pu.start) % L) < (pu.end - pu.start)
                k = k - pu.loss * on
        return np.fft.fft(k) / ns * np.exp(-1j * np.pi * np.arange(ns) / ns)

    j = 1
    ref = sampled(pulses, j)[:n + 1]  # midpoint rule at p_i = (i + 1/2) L / ns
    # the time-domain law (for simulations) is the same function
    law = faulted_meshes(case.model, L, pulses)[j]
    k_manual = np.fft.ifft(sampled(pulses, j) * np.exp(1j * np.pi * np.arange(ns) / ns)) * ns
    assert np.abs(law.value(p) - k_manual.real).max() < 1e-6 * law.mean
    assert law.mean == pytest.approx(c[j, n].real, rel=1e-12)
    # the midpoint rule's error for a jump: about loss / ns per edge
    limit = 4 * pulses[0].loss / ns
    assert np.abs(c[j, n:] - ref).max() < limit
    moved = [type(pu)(pu.mesh, pu.start + 1, pu.end + 1, pu.loss) for pu in pulses]
    assert np.abs(faulted_mesh_coefficients(case.model, L, moved, n)[j, n:] - ref).max() \
        > 100 * limit


# ------------------------------------------------------------------ spectra
def test_long_period_route_on_the_healthy_stage_is_the_mesh_period_steady_state(gb, spectra):
    ref = planetary_spectrum(gb)
    h = spectra["healthy26"]
    assert h.success and h.period_cycles == 26
    top = ref.amplitudes.max()
    # the healthy lines sit at multiples of f_c: orders 26 k of f_c / 26
    got = {int(k) // 26: a for k, a in zip(h.orders, h.amplitudes, strict=True) if k % 26 == 0}
    diff = max(abs(a - got.get(int(k), 0.0)) for k, a in zip(ref.orders, ref.amplitudes,
                                                             strict=True))
    assert diff / top < 1e-8
    off = h.amplitudes[h.orders % (26 * 4) != 0].max(initial=0.0)
    assert off / top < 1e-12  # McFadden & Smith: only planet-pass multiples, to round-off
    # control: a missing sun tooth changes the lines far above that
    s = spectra["sun"]
    assert s.amplitudes[s.orders % (26 * 4) != 0].max() / top > 1e-3


def test_sun_fault_lines_on_the_sun_lattice(gb, spectra):
    s = spectra["sun"]
    assert s.success and s.period_cycles == 26, s.message
    zs, zr, n = 26, 94, 4
    step = math.gcd(zs + zr, n * zs)  # f_s = (Z_s + Z_r) f_c / Z_s, N f_c: in f_c / Z_s
    assert np.all(_strong(s) % step == 0)
    f_sf = s.details["fault_frequencies_hz"]["sun_fault"]
    assert f_sf == pytest.approx(n * s.mesh_hz / zs, rel=1e-12)  # N (f_s - f_c)
    k_sf = int(round(f_sf / (s.carrier_hz / zs)))
    top = s.amplitudes.max()
    assert s.amplitude_at(k_sf) > 1e-6 * top and s.kinds[k_sf - 1] == "fault"
    assert spectra["healthy26"].amplitude_at(k_sf) < 1e-12 * top  # control: healthy, none
    # control: a planet fault's lines leave the sun lattice
    p = spectra["planet"]
    u = p.frequencies_hz[p.amplitudes > 1e-9 * p.amplitudes.max()] / (
        step * p.carrier_hz / zs)
    assert np.abs(u - np.round(u)).max() > 1e-3


def test_planet_fault_at_the_planet_fault_frequency(gb, spectra):
    p = spectra["planet"]
    assert p.success and p.period_cycles == 34, p.message
    f_pc = p.details["fault_frequencies_hz"]["planet_fault"]
    assert p.details["fundamental_hz"] == pytest.approx(f_pc, rel=1e-12)  # f_m / Z_p
    fault = np.array(p.kinds) == "fault"
    assert p.amplitudes[fault].max() > 1e-3 * p.amplitudes.max()
    # lines off the carrier orders (multiples of f_c = 34 units of f_c / 34)
    off = p.amplitudes[p.orders % 34 != 0]
    assert off.max() > 1e-3 * p.amplitudes.max()


def test_ring_fault_lines_at_multiples_of_the_ring_fault_frequency(gb, spectra):
    r = spectra["ring"]
    assert r.success and r.period_cycles == 94, r.message
    f_rf = r.details["fault_frequencies_hz"]["ring_fault"]
    assert f_rf == pytest.approx(4 * r.carrier_hz, rel=1e-12)  # N f_c
    unit = r.carrier_hz / 94
    k_rf = int(round(f_rf / unit))
    assert np.all(_strong(r) % k_rf == 0)
    ref = planetary_spectrum(gb)
    healthy = np.array([ref.amplitude_at(int(k) // 94) for k in r.orders])
    assert np.abs(r.amplitudes - healthy).max() > 1e-3 * r.amplitudes.max()
    # control: the planet fault puts lines off N f_c
    p = spectra["planet"]
    assert np.any(_strong(p) % (4 * 34) != 0)


def test_cli_spectrum_of_a_faulted_stage(gb, tmp_path, capsys):
    import json

    from validation.cli.main import main

    text = open(CONFIG).read()
    good = tmp_path / "sun.toml"
    good.write_text(text + '\n[[faults]]\ngear = "stage.sun"\ntype = "missing"\ntooth = 3\n')
    assert main(["spectrum", "--config", str(good), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["period_mesh_cycles"] == 26 and d["success"]
    assert any(ln["kind"] == "fault" for ln in d["lines"])
    bad = tmp_path / "crack.toml"
    bad.write_text(text + '\n[[faults]]\ngear = "stage.sun"\ntype = "crack"\ndepth = 0.001\n')
    out = tmp_path / "out"
    assert main(["spectrum", "--config", str(bad), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "faults[0].type = 'crack': expected" in err
    assert not out.exists()


def test_cli_floquet_refuses_a_faulted_stage_and_modes_says_so(tmp_path, capsys):
    from validation.cli.main import main

    path = tmp_path / "sun.toml"
    path.write_text(open(CONFIG).read()
                    + '\n[[faults]]\ngear = "stage.sun"\ntype = "missing"\ntooth = 3\n')
    assert main(["floquet", "--config", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "faults[0].gear = 'stage.sun': floquet of a faulted" in err
    assert main(["modes", "--config", str(path)]) == 0
    assert "the [[faults]] are not in the modes" in capsys.readouterr().out
    # control: the healthy description's floquet runs
    assert main(["floquet", "--config", CONFIG]) == 0


def test_dataset_analysis_refuses_a_planetary_description(gb):
    from validation.sweep.dataset import dataset_case

    with pytest.raises(ValueError, match=r"^planetary: the dataset analysis is not built"):
        dataset_case(gb, fault_size=1e-4)
    with pytest.raises(ValueError, match=r"^model = 'exudyn-beam'"):  # control: its own check
        dataset_case(gb, model="exudyn-beam")


# ------------------------------------------------------------------ star stage (carrier held)
def _star(gb, faults=(), positions=None):
    """The shipped stage with the carrier held (its torsional spring and damper moved from
    the ring to the carrier) and the ring on the output shaft."""
    d = gearbox_to_dict(gb)
    p = d["planetary"][0]
    p["held"] = "carrier"
    p["ring"]["shaft"], p["ring"]["position"] = p["carrier"].pop("shaft"), \
        p["carrier"].pop("position")
    p["carrier"]["torsional_stiffness"] = p["ring"].pop("torsional_stiffness")
    p["carrier"]["torsional_damping"] = p["ring"].pop("torsional_damping")
    if positions is not None:
        p["planet"]["positions_deg"] = list(positions)
    d["faults"] = list(faults)
    return gearbox_from_dict(d)


#: the harmonic balance's residual tolerance: the symmetry-breaking part measured follows it
#: (4.9e-13, 4.3e-14 of the strongest line at 1e-12, 1e-14), so the limits are 100 RTOL
RTOL = 1e-13


def _equal_weight_lines(g):
    """Line amplitudes ``|sum_n F_nl|`` (planets weighted equally) of the faulted star
    stage's ring-mesh forces, ``l`` in harmonics of ``f_m / L``."""
    from models.gears.planetary_faults import fault_pulses
    from validation.spectrum.planetary_faulted import faulted_ring_forces

    case = planetary_load_case(g, 0)
    L, pulses = fault_pulses(case.model, g.planetary[0], stage_faults(g, 0), True)
    l, F, res = faulted_ring_forces(case, pulses, L, 8 * L, rtol=RTOL)
    assert res.success
    keep = l > 0
    return L, l[keep], np.abs(F[:, keep].sum(axis=0))


def test_star_stage_healthy_long_period_is_the_mesh_period_steady_state(gb):
    star = _star(gb)
    ref = planetary_spectrum(star)
    h = faulted_planetary_spectrum(star, period_cycles=26)
    assert ref.success and h.success and h.carrier_hz == 0
    got = {int(k) // 26: a for k, a in zip(h.orders, h.amplitudes, strict=True) if k % 26 == 0}
    diff = max(abs(a - got[int(k)]) for k, a in zip(ref.orders, ref.amplitudes, strict=True))
    assert diff / ref.amplitudes.max() < 1e-8  # measured 5.8e-11: two exact routes
    off = h.amplitudes[h.orders % 26 != 0].max(initial=0.0)
    assert off / ref.amplitudes.max() < 1e-12  # planets fixed in space: mesh harmonics only


def test_star_stage_sun_fault_converges_and_keeps_the_cyclic_symmetry(gb):
    """A sun tooth meets the N equally spaced, fixed planets at equal intervals of a sun
    revolution and planet n's mesh phase is the same shift (``Z_s psi_n / 2 pi`` mesh cycles):
    the planets' summed force repeats N times per sun revolution, so it has lines only at
    multiples of ``N f_s`` (``l % N == 0`` in units of ``f_m / Z_s``), and the mesh line
    ``l = Z_s`` (26, not a multiple of 4) cancels exactly."""
    fault = {"gear": "stage.sun", "type": "missing", "tooth": 3}
    s = faulted_planetary_spectrum(_star(gb, [fault]))
    assert s.success and s.period_cycles == 26, s.message
    assert s.amplitudes[np.array(s.kinds) == "fault"].max() > 1e-3 * s.amplitudes.max()
    L, l, a = _equal_weight_lines(_star(gb, [fault]))
    assert L == 26
    assert a[l % 4 != 0].max() < 100 * RTOL * a.max()
    assert a[l == 26][0] < 100 * RTOL * a.max()
    assert a[l == 4][0] > 1e-3 * a.max()  # the sun fault frequency N f_s itself
    # control: one planet 3 deg off its place breaks the symmetry far above round-off
    _, l2, a2 = _equal_weight_lines(_star(gb, [fault], positions=(0, 93, 180, 270)))
    assert a2[l2 % 4 != 0].max() > 1e-4 * a2.max()

"""``simulate``, ``compare``, ``identify``, ``campbell`` and ``dataset-export`` on a stand-alone
planetary stage (models/examples/planetary_transducer.toml: the Lin & Parker stage, N = 4,
Z_s / Z_p / Z_r = 26 / 34 / 94, ring held, 3000 rpm, 200 N m, a radial ring transducer).

Each check against something independent, each with a negative control:
- simulate: the time simulation's transducer lines against the periodic steady state
  (control: the steady state with the planets in phase);
- compare: a record the time simulation produced (one settled revolution, repeated, with
  seeded noise) against the predicted lines: every peak explained, no line missed (controls:
  the description with 3 planets, and with 30 / 32 sun / planet teeth, fail);
- identify: an injected planet-bearing and sun-mesh stiffness recovered from a synthetic set
  of natural frequencies within 3 reported standard uncertainties (controls: 3 planets,
  bounds that exclude the injected value, do not fit);
- campbell: the gyroscopic split of a translational pair against first-order perturbation
  theory ``Delta f = Omega |phi_a^T G phi_b| / 2 pi`` (control: without the gyroscopic terms
  nothing moves, the prediction fails);
- dataset-export: an exported noise-free record against the time simulation (control: the
  record of another load);
- bad input: one line naming the field, exit 2, nothing written.
"""

import json
from pathlib import Path

import numpy as np
import pytest
from scipy.linalg import eigh

from models.core.planetary import lumped_planetary, planetary_matrices, planetary_modes
from models.description import load_gearbox, with_value
from models.sensors import HOUSING_MASS_KG
from validation.cli.main import main
from validation.spectrum.planetary import planetary_spectrum

ROOT = Path(__file__).resolve().parents[1]
CONFIG = str(ROOT / "models" / "examples" / "planetary_transducer.toml")
F_MESH = 94 * 3000 / 60 * 26 / 120  # f_m = Z_r f_c (Hz)
F_C = 3000 / 60 * 26 / 120  # carrier (Hz)


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out = capsys.readouterr()
    return code, out.out, out.err


# ----------------------------------------------------------------------------- simulate
@pytest.fixture(scope="module")
def simulated(tmp_path_factory):
    """One settled carrier revolution of the stage by ``gearbox-floquet simulate``."""
    out = tmp_path_factory.mktemp("sim") / "sim"
    assert main(["simulate", "--config", CONFIG, "--duration", "0.05", "--out", str(out)]) == 0
    return out


def _spectra(path):
    rows = np.genfromtxt(path / "spectra.csv", delimiter=",", names=True, dtype=None,
                         encoding="utf-8")
    return rows["order"], rows["simulated_N"], rows["steady_state_N"]


@pytest.mark.slow
def test_simulate_lines_agree_with_the_steady_state(simulated):
    summary = json.loads((simulated / "summary.json").read_text())
    assert summary["revolutions"] == 1 and summary["success"]
    k, sim, steady = _spectra(simulated)
    top = steady.max()
    # DOP853 at rtol 1e-6 after the transient decays to 1e-6: measured 1.8e-5
    assert np.abs(sim - steady).max() / top < 1e-4
    assert summary["line_difference"] < 1e-4
    # control: the steady state with every planet's meshes in phase (no Parker phasing) is
    # another signal, and the same comparison shows it
    gb = load_gearbox(CONFIG)
    wrong = planetary_spectrum(gb, phases=np.zeros(8), fmax_hz=k.max() * F_C + 1)
    w = np.array([wrong.amplitude_at(int(o)) for o in k])
    assert np.abs(sim - w).max() / top > 1e-2
    # the time series' columns: t, signal (N), the acceleration proxy, 4 ring forces
    ts = np.genfromtxt(simulated / "timeseries.csv", delimiter=",", names=True)
    assert ts.dtype.names[:3] == ("t_s", "ring_sensor", "ring_sensor_acceleration")
    assert np.allclose(ts["ring_sensor_acceleration"] * HOUSING_MASS_KG, ts["ring_sensor"],
                       rtol=1e-9)
    assert (simulated / "spectra.png").stat().st_size > 10_000


# ----------------------------------------------------------------------------- compare
def _record(simulated, tmp_path, repeats=40, noise=0.05, seed=1, unit="N"):
    """The simulated revolution repeated (the settled signal's period is one revolution)
    with seeded white noise (N rms), and its measurement description; in m/s^2 the force
    over the housing mass."""
    ts = np.genfromtxt(simulated / "timeseries.csv", delimiter=",", names=True)
    x = np.tile(ts["ring_sensor"], repeats)
    x = x + np.random.default_rng(seed).normal(0.0, noise, x.size)
    x = x / (HOUSING_MASS_KG if unit == "m/s^2" else 1.0)
    np.savetxt(tmp_path / "ring.csv", x[:, None], delimiter=",", header="ring", comments="")
    fs = 8 * F_MESH
    meas = tmp_path / "meas.toml"
    meas.write_text(f'[measurement]\nspeed_rpm = 3000.0\nresolution_hz = 2.0\n\n[[channels]]\n'
                    f'file = "ring.csv"\ncolumn = "ring"\nsensor = "ring_sensor"\nunit = "{unit}"\n'
                    f'sample_rate = {fs!r}\n')
    return meas


@pytest.mark.slow
def test_compare_a_simulated_record_explains_every_peak(simulated, tmp_path, capsys):
    meas = _record(simulated, tmp_path)
    code, out, err = run(capsys, "compare", meas, "--config", CONFIG, "--json", "--out",
                         tmp_path / "cmp")
    assert code == 0, err
    d = json.loads(out)
    assert d["success"] and all(c["passed"] for c in d["checks"].values())
    assert d["checks"]["all_peaks_explained"]["passed"]
    peaks = d["channels"]["ring"]["peaks"]
    assert len(peaks) > 20 and all(p["status"] == "explained" for p in peaks)
    origins = {p["origin"] for p in peaks}
    assert {"stage 1 planet-pass", "stage mesh x1 - 2 f_c", "stage mesh x1 + 2 f_c",
            "stage mesh x2"} <= origins
    # McFadden & Smith: Z_r / N = 23.5, no line at f_m itself
    assert not any(abs(p["frequency_hz"] - F_MESH) < 3.0 for p in peaks)
    assert {p.name for p in (tmp_path / "cmp").iterdir()} >= {"report.md", "compare.json",
                                                             "ring.png"}
    # the same record as the housing-acceleration proxy (m/s^2): the lines over the mass
    (tmp_path / "acc").mkdir()
    acc = _record(simulated, tmp_path / "acc", unit="m/s^2")
    code, out, err = run(capsys, "compare", acc, "--config", CONFIG, "--json", "--out", "")
    assert code == 0, err
    assert json.loads(out)["channels"]["ring"]["unit"] == "m/s^2"
    # controls: the same record against a stage with 3 planets, and with 30 / 32 sun /
    # planet teeth (Z_r = 94 kept): unexplained peaks and missed lines fail the verdict
    text = Path(CONFIG).read_text()
    other = tmp_path / "sun30.toml"  # one --set at a time would break Z_r = Z_s + 2 Z_p
    other.write_text(text.replace("teeth = 26\n", "teeth = 30\n").replace("teeth = 34\n",
                                                                          "teeth = 32\n"))
    assert other.read_text() != text
    for cfg, args in ((CONFIG, ["--set", "planetary[0].planet.count=3"]), (other, [])):
        code, out, err = run(capsys, "compare", meas, "--config", cfg, "--json", "--out", "",
                             *args)
        assert code == 1, err
        d = json.loads(out)
        assert not d["success"]
        assert not d["checks"]["all_peaks_explained"]["passed"]
        assert not d["checks"]["no_missed_lines"]["passed"]


@pytest.mark.slow
def test_compare_a_faulted_record_needs_the_fault(tmp_path, capsys):
    """A missing sun tooth's record (the planetary_dataset's housing-acceleration proxy, 8
    fault periods of 13 revolutions, seeded noise) is explained by the faulted stage's lines;
    control: the healthy stage leaves the fault's lines (multiples of f_c / 13) unexplained."""
    from validation.sweep.planetary_dataset import planetary_dataset_case

    gb = load_gearbox(CONFIG)
    r = planetary_dataset_case(gb, fault_member="sun", fault_size=1.0, revolutions=13 * 8,
                               noise_rms=0.01, seed=2)
    np.savetxt(tmp_path / "rec.csv", r["signal"][:, None], delimiter=",", header="ring",
               comments="")
    meas = tmp_path / "meas.toml"
    meas.write_text(f'[measurement]\nspeed_rpm = 3000.0\nresolution_hz = 0.25\n[[channels]]\n'
                    f'file = "rec.csv"\ncolumn = "ring"\nsensor = "ring_sensor"\n'
                    f'unit = "m/s^2"\nsample_rate = {float(r["fs_hz"])!r}\n')
    faulted = tmp_path / "faulted.toml"
    faulted.write_text(Path(CONFIG).read_text() + '\n[[faults]]\ngear = "stage.sun"\n'
                       'type = "missing"\ntooth = 0\n')
    code, out, err = run(capsys, "compare", meas, "--config", faulted, "--json", "--out", "")
    assert code == 0, err
    d = json.loads(out)
    assert d["success"] and d["details"]["explained"] == d["details"]["peaks"] > 50
    code, out, err = run(capsys, "compare", meas, "--config", CONFIG, "--json", "--out", "")
    assert code == 1, err
    d = json.loads(out)
    assert not d["checks"]["all_peaks_explained"]["passed"]
    assert d["details"]["unexplained"] > d["details"]["explained"]


def test_compare_takes_the_speed_from_a_tachometer(tmp_path, capsys):
    """A healthy record (the planetary_dataset signal, 40 revolutions) with a 1 pulse/rev
    tachometer on the motor shaft: the speed read from it is 3000 rpm and the verdict that of
    the stated speed; control: the same pulses read as 2 per revolution (1500 rpm) leave the
    peaks unexplained."""
    from validation.sweep.planetary_dataset import planetary_dataset_case

    r = planetary_dataset_case(load_gearbox(CONFIG), fault_size=0.0, revolutions=40,
                               noise_rms=0.01, seed=4)
    x, fs = r["signal"], float(r["fs_hz"])
    t = np.arange(x.size) / fs
    tach = 5.0 * (np.sin(2 * np.pi * 50.0 * t + 0.3) > 0)  # the sun's input shaft at 50 Hz
    np.savetxt(tmp_path / "rec.csv", np.column_stack([x, tach]), delimiter=",",
               header="ring,tach", comments="")
    ring = (f'[[channels]]\nfile = "rec.csv"\ncolumn = "ring"\nsensor = "ring_sensor"\n'
            f'unit = "m/s^2"\nsample_rate = {fs!r}\n')
    tach_ch = f'[[channels]]\nfile = "rec.csv"\ncolumn = "tach"\nunit = "V"\nsample_rate = {fs!r}\n'
    res = {}
    for key, head in (("speed", "speed_rpm = 3000.0\n"),
                      ("tach1", 'tachometer = "tach"\npulses_per_rev = 1\n'),
                      ("tach2", 'tachometer = "tach"\npulses_per_rev = 2\n')):
        meas = tmp_path / f"{key}.toml"
        meas.write_text(f"[measurement]\n{head}resolution_hz = 2.0\n{ring}"
                        + (tach_ch if key != "speed" else ""))
        code, out, err = run(capsys, "compare", meas, "--config", CONFIG, "--json", "--out", "")
        assert code in (0, 1), err
        res[key] = (code, json.loads(out))
    assert res["tach1"][1]["speed_rpm"] == pytest.approx(3000.0, rel=1e-4)
    assert "speed from the tachometer" in res["tach1"][1]["message"]
    assert res["tach1"][0] == res["speed"][0]
    assert res["tach1"][1]["details"]["explained"] == res["speed"][1]["details"]["explained"]
    assert res["speed"][1]["checks"]["all_peaks_explained"]["passed"]
    code, d = res["tach2"]
    assert code == 1 and d["speed_rpm"] == pytest.approx(1500.0, rel=1e-4)
    assert not d["checks"]["all_peaks_explained"]["passed"]


# ----------------------------------------------------------------------------- dataset-export
@pytest.mark.slow
def test_dataset_export_record_matches_the_time_simulation(simulated, tmp_path, capsys):
    h5py = pytest.importorskip("h5py")
    pytest.importorskip("pyarrow")
    from validation.sweep.batch import run_sweep

    sweep = (f'[sweep]\nanalysis = "planetary_dataset"\nconfig = "{Path(CONFIG).as_posix()}"\n'
             'fault_member = "sun"\nrevolutions = 1\nnoise_rms = 0.0\n\n[grid]\n'
             '"sweep.fault_size" = [0.0]\n"load.torque" = [200.0, 150.0]\n')
    out = tmp_path / "ds"
    assert run_sweep(sweep, out, workers=1, progress=False).n_failed == 0
    code, text, err = run(capsys, "dataset-export", out, "--json")
    assert code == 0, err
    man = json.loads(text)
    assert man["rows"] == 2
    k, sim, _ = _spectra(simulated)
    ref = sim / HOUSING_MASS_KG  # the simulated lines as the housing-acceleration proxy
    amp = {}
    import pyarrow.parquet as pq

    rows = pq.read_table(out / "dataset" / "labels.parquet").to_pylist()
    with h5py.File(out / "dataset" / "signals.h5", "r") as h5:
        for r in rows:
            x = h5[r["case"]]["housing_acceleration"][()]
            c = 2 * np.abs(np.fft.rfft(x)) / x.size  # one revolution: bin k = order k
            n = min(c.size - 1, int(k.max()))
            amp[r["load_torque"]] = (c[1:n + 1], n)
    a, n = amp[200.0]
    top = ref.max()
    # exact steady state (dataset) vs DOP853 time simulation: 1.8e-5 of the strongest line
    assert np.abs(a - ref[:n]).max() / top < 1e-4
    # control: the 150 N m record is another machine state, 25 % off at the strongest line
    b, _ = amp[150.0]
    assert np.abs(b - ref[:n]).max() / top > 0.1


# ----------------------------------------------------------------------------- identify
def _targets(tmp_path, noise=5e-4, count=10):
    gb = load_gearbox(CONFIG)
    true = with_value(with_value(gb, "planetary[0].planet.bearing_stiffness", 1.6e8),
                      "planetary[0].sun_mesh.mean", 4.0e8)
    m = planetary_modes(true.planetary[0])
    f = np.unique(np.round(m.frequencies[m.frequencies > 0], 6))[:count]  # a pair: one target
    f = f * (1 + noise * np.random.default_rng(0).standard_normal(f.size))
    p = tmp_path / "modes.csv"
    p.write_text("frequency_hz\n" + "\n".join(f"{v:.6f}" for v in f) + "\n")
    return p


PARAMS = ("--param", "planetary[0].planet.bearing_stiffness=3e7:5e8",
          "--param", "planetary[0].sun_mesh.mean=1e8:2e9")


def test_identify_recovers_injected_stiffnesses(tmp_path, capsys):
    targets = _targets(tmp_path)
    code, out, err = run(capsys, "identify", "--config", CONFIG, "--targets", targets, *PARAMS,
                         "--json", "--out", tmp_path / "id")
    assert code == 0, err
    d = json.loads(out)
    truth = {"planetary[0].planet.bearing_stiffness": 1.6e8, "planetary[0].sun_mesh.mean": 4e8}
    for p in d["parameters"]:
        # within 3 of the estimator's standard uncertainties (from the 5e-4 scatter)
        assert abs(p["identified"] - truth[p["path"]]) < 3 * p["uncertainty"]
        assert p["uncertainty"] < 0.01 * truth[p["path"]]
        assert abs(p["start"] - truth[p["path"]]) > 10 * p["uncertainty"]  # it moved
    assert "bearing_stiffness = 1.6" in (tmp_path / "id" / "updated.toml").read_text()
    # controls: a stage with 3 planets cannot reach the targets; nor can bounds that
    # exclude the injected bearing stiffness
    for extra in (("--set", "planetary[0].planet.count=3", *PARAMS),
                  ("--param", "planetary[0].planet.bearing_stiffness=3e7:1.3e8",
                   "--param", "planetary[0].sun_mesh.mean=1e8:2e9")):
        code, out, err = run(capsys, "identify", "--config", CONFIG, "--targets", targets,
                             *extra, "--json", "--out", "")
        assert code == 1, err
        d = json.loads(out)
        assert not d["success"] and "planetary model: FAILED" in d["message"]


@pytest.mark.slow
def test_identify_on_the_grc_chain_recovers_injected_stiffnesses(tmp_path, capsys):
    """The joined GRC model (planetary stage + two parallel stages): a planet-bearing and an
    intermediate-shaft bearing stiffness from 14 natural frequencies with 5e-4 scatter."""
    grc = str(ROOT / "models" / "examples" / "grc_750kw.toml")
    from models.core.planetary_chain import planetary_chain

    truth = {"planetary[0].planet.bearing_stiffness": 2.6e9, "bearings.ims-a.stiffness_y": 1.5e9}
    gb = load_gearbox(grc)
    for path, v in truth.items():
        gb = with_value(gb, path, v)
    f = planetary_chain(gb).modes().frequencies
    f = np.unique(np.round(f[f > 1.0], 6))[:14]
    f = f * (1 + 5e-4 * np.random.default_rng(0).standard_normal(f.size))
    targets = tmp_path / "grc_modes.csv"
    targets.write_text("frequency_hz\n" + "\n".join(f"{v:.6f}" for v in f) + "\n")
    params = ("--param", "planetary[0].planet.bearing_stiffness=5e8:1e10",
              "--param", "bearings.ims-a.stiffness_y=3e8:1e10")
    code, out, err = run(capsys, "identify", "--config", grc, "--targets", targets, *params,
                         "--json", "--out", "")
    assert code == 0, err
    for p in json.loads(out)["parameters"]:
        assert abs(p["identified"] - truth[p["path"]]) < 3 * p["uncertainty"]
        assert p["uncertainty"] < 0.02 * truth[p["path"]]
    # control: the GRC with four planets does not reach the targets
    code, out, err = run(capsys, "identify", "--config", grc, "--targets", targets, *params,
                         "--set", "planetary[0].planet.count=4", "--json", "--out", "")
    assert code == 1, err
    assert not json.loads(out)["success"]


# ----------------------------------------------------------------------------- campbell
def _pair_split_coefficient(stage):
    """First-order gyroscopic split (Hz per rad/s) of the lowest translational pair:
    ``|phi_a^T G phi_b| / 2 pi`` with M-normalised shapes at rest."""
    m, k, g, _ = planetary_matrices(lumped_planetary(stage))
    w2, phi = eigh(k, m)
    f = np.sqrt(np.clip(w2, 0, None)) / (2 * np.pi)
    i = next(i for i in range(len(f) - 1) if f[i] > 1 and abs(f[i + 1] - f[i]) < 1e-6 * f[i])
    return abs(phi[:, i] @ g @ phi[:, i + 1]) / (2 * np.pi), f[i]


def test_campbell_gyroscopic_split_matches_perturbation_theory(capsys):
    gb = load_gearbox(CONFIG)
    coef, f0 = _pair_split_coefficient(gb.planetary[0])
    speeds = "300,600"
    code, out, err = run(capsys, "campbell", "--config", CONFIG, "--speeds", speeds, "--json")
    assert code == 0, err
    d = json.loads(out)
    rest = np.asarray(d["rest_hz"])
    F = np.asarray(d["frequencies_hz"])
    i = int(np.argmin(np.abs(rest - f0)))
    omega = np.asarray(d["carrier_speed_rad_s"])
    assert np.allclose(omega, 2 * np.pi * F_C * np.array([300, 600]) / 3000, rtol=1e-12)
    split = F[:, i + 1] - F[:, i]
    # first order in Omega; the neglected order is at most Omega / omega_0 = 1.5e-3 at 600
    # rpm (measured 2e-7 and 8e-7: the pair's second-order shifts are alike)
    assert np.allclose(split, coef * omega, rtol=3e-3)
    # a single (rotational) mode moves to second order: 4x for twice the speed
    j = d["labels"].index("planetary rotational")
    s = F[:, j] - rest[j]
    assert abs(s[1] / s[0] - 4.0) < 4e-3  # measured 3.9999992
    # control: without the gyroscopic and centripetal terms nothing moves, and the pair's
    # split is not the perturbation prediction
    code, out, err = run(capsys, "campbell", "--config", CONFIG, "--speeds", speeds, "--json",
                         "--no-gyroscopic")
    assert code == 0, err
    d0 = json.loads(out)
    F0 = np.asarray(d0["frequencies_hz"])
    assert d0["largest_shift_hz"] == 0.0 and np.array_equal(F0, np.tile(rest, (2, 1)))
    assert not np.allclose(F0[:, i + 1] - F0[:, i], coef * omega, rtol=3e-3)


def test_campbell_figure_written(tmp_path, capsys):
    code, out, err = run(capsys, "campbell", "--config", CONFIG, "--speeds", "500:3500:7",
                         "--out", tmp_path / "c")
    assert code == 0, err
    assert "wrote" in out and (tmp_path / "c" / "campbell.png").stat().st_size > 10_000


# ----------------------------------------------------------------------------- bad input
def _meas(tmp_path, sensor="ring_sensor", unit="N"):
    np.savetxt(tmp_path / "r.csv", np.zeros((4096, 1)), delimiter=",", header="ring",
               comments="")
    p = tmp_path / "m.toml"
    p.write_text(f'[measurement]\nspeed_rpm = 3000.0\n[[channels]]\nfile = "r.csv"\n'
                 f'column = "ring"\nsensor = "{sensor}"\nunit = "{unit}"\n'
                 'sample_rate = 8000.0\n')
    return p


@pytest.mark.parametrize("case, words", [
    ("sensor", "channels[0].sensor = 'input.angular_velocity': expected 'ring_sensor'"),
    ("unit", "channels[0].unit = 'rad': expected a unit of force or acceleration"),
    ("excitation", "--excitation transient: a planetary stage's record"),
    ("model", "--model exudyn-beam: the ring transducer's lines"),
])
def test_compare_bad_input_one_line(tmp_path, capsys, case, words):
    meas = _meas(tmp_path, **({"sensor": "input.angular_velocity"} if case == "sensor" else
                              {"unit": "rad"} if case == "unit" else {}))
    extra = {"excitation": ["--excitation", "transient"],
             "model": ["--model", "exudyn-beam"]}.get(case, [])
    out_dir = tmp_path / "cmp"
    code, out, err = run(capsys, "compare", meas, "--config", CONFIG, "--out", out_dir, *extra)
    assert code == 2 and out == "" and err.strip().count("\n") == 0
    assert words in err, err
    assert not out_dir.exists()


@pytest.mark.parametrize("argv, words", [
    (["identify", "--targets", "MODES", "--param",
      "planetary[0].planet.bearing_stiffness=3e7:5e8", "--quantity", "floquet"],
     "--quantity = 'floquet': expected 'natural' or 'damped' for a planetary stage"),
    (["identify", "--targets", "MEAS", "--param",
      "planetary[0].planet.bearing_stiffness=3e7:5e8"],
     "expected modes.csv or the JSON of `modes --json` for a planetary stage"),
    (["identify", "--targets", "MODES", "--param", "planetary[0].planet.count=2:5"],
     "--param planetary[0].planet.count = 4: expected a real-valued field"),
    (["simulate", "--duration", "0.01", "--set", "planetary[0].held=carrier"],
     "planetary[0].held = 'carrier': expected 'ring'"),
    (["simulate", "--duration", "0.01", "--set", "planetary[0].sun.mass=-1"],
     "planetary[0].sun.mass"),
    (["campbell", "--model", "exudyn-modal"], "--model exudyn-modal: the Campbell diagram"),
    (["simulate", "--duration", "1e4"], "--duration = 10000: expected <= "),
])
def test_other_commands_bad_input_one_line(tmp_path, capsys, argv, words):
    modes = _targets(tmp_path)
    meas = _meas(tmp_path)
    argv = [str(modes) if a == "MODES" else str(meas) if a == "MEAS" else a for a in argv]
    out_dir = tmp_path / "o"
    code, out, err = run(capsys, *argv, "--config", CONFIG, "--out", out_dir)
    assert code == 2 and out == "" and err.strip().count("\n") == 0, err
    assert words in err, err
    assert not out_dir.exists()


def test_simulate_refuses_a_faulted_stage(tmp_path, capsys):
    text = Path(CONFIG).read_text() + ('\n[[faults]]\ngear = "stage.sun"\ntype = "missing"\n'
                                       'tooth = 0\n')
    cfg = tmp_path / "faulted.toml"
    cfg.write_text(text)
    code, out, err = run(capsys, "simulate", "--config", cfg, "--out", tmp_path / "o")
    assert code == 2 and out == "" and err.strip().count("\n") == 0
    assert "faults[0].gear = 'stage.sun': the time simulation of a faulted planetary" in err
    assert not (tmp_path / "o").exists()


def test_chain_compare_simulate_refused_naming_what(capsys):
    grc = str(ROOT / "models" / "examples" / "grc_750kw.toml")
    for argv, what in ((["compare", "m.toml"], "m.toml"),
                       (["simulate"], "--duration = 0.5: expected >= 2.716 s (one carrier")):
        code, out, err = run(capsys, *argv, "--config", grc)
        assert code == 2 and out == "" and err.strip().count("\n") == 0
        assert what in err

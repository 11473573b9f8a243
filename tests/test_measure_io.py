"""Measurement description and readers: every format round-trips known samples; every bad
input is one line naming its field."""

import numpy as np
import pytest
import scipy.io.wavfile

from models import testbed
from validation.measure import MeasurementError, check_sensors, load_measurement, read_measurement

FS = 1000.0
N = 2000
T = np.arange(N) / FS
A = np.sin(2 * np.pi * 50 * T)
B = 0.5 * np.cos(2 * np.pi * 120 * T)


def _toml(tmp_path, channels, meas='speed_rpm = 1710.0'):
    text = f"[measurement]\n{meas}\n" + "".join(
        "[[channels]]\n" + "".join(f"{k} = {v!r}\n".replace("'", '"') for k, v in c.items())
        for c in channels)
    p = tmp_path / "meas.toml"
    p.write_text(text)
    return p


def _csv(tmp_path, cols, name="meas.csv"):
    names = list(cols)
    arr = np.column_stack([cols[k] for k in names])
    np.savetxt(tmp_path / name, arr, delimiter=",", header=",".join(names), comments="")


SENSOR = "input-far.housing_acceleration_y"


def test_csv_with_time_column_and_sample_rate(tmp_path):
    _csv(tmp_path, {"t": T, "acc": A, "acc2": B})
    p = _toml(tmp_path, [
        dict(file="meas.csv", column="acc", sensor=SENSOR, unit="g", time_column="t"),
        dict(file="meas.csv", column="acc2", sensor=SENSOR, unit="m/s^2", sample_rate=FS),
    ])
    rec = read_measurement(load_measurement(p))
    a, b = rec.channels["acc"], rec.channels["acc2"]
    assert a.fs == pytest.approx(FS, rel=1e-9) and b.fs == FS
    np.testing.assert_allclose(a.x, 9.80665 * A, atol=1e-12)  # g -> m/s^2
    np.testing.assert_allclose(b.x, B, atol=1e-15)
    assert not a.clipped and not b.clipped
    check_sensors(rec.measurement, testbed())


def test_npy_npz_wav_formats(tmp_path):
    np.save(tmp_path / "m.npy", np.column_stack([A, B]))
    np.savez(tmp_path / "m.npz", acc=A, t=T)
    scipy.io.wavfile.write(tmp_path / "m.wav", int(FS), np.round(A * 16000).astype(np.int16))
    p = _toml(tmp_path, [
        dict(file="m.npy", column=1, sensor=SENSOR, unit="m/s^2", sample_rate=FS, name="b"),
        dict(file="m.npz", column="acc", sensor=SENSOR, unit="m/s^2", time_column="t",
             name="a"),
        dict(file="m.wav", column=0, sensor=SENSOR, unit="m/s^2", scale=2.0, name="w"),
    ])
    rec = read_measurement(load_measurement(p))
    np.testing.assert_allclose(rec.channels["b"].x, B)
    np.testing.assert_allclose(rec.channels["a"].x, A)
    w = rec.channels["w"]
    assert w.fs == FS
    # int16 full scale 32768: 16000/32768 * 2 = 0.9765625 per unit of A, within rounding
    np.testing.assert_allclose(w.x, 2 * np.round(A * 16000) / 32768, atol=1e-12)


def test_uff58_and_tdms(tmp_path):
    pyuff = pytest.importorskip("pyuff")
    nptdms = pytest.importorskip("nptdms")
    u = pyuff.UFF(str(tmp_path / "m.uff"))
    u.write_sets(pyuff.prepare_58(
        binary=0, id1="acc", func_type=1, rsp_node=1, rsp_dir=1, ref_node=0, ref_dir=0,
        data=A, x=T, abscissa_spacing=1, abscissa_min=0.0, abscissa_inc=1 / FS, num_pts=N,
        ord_data_type=4, abscissa_spec_data_type=17, ordinate_spec_data_type=12,
        orddenom_spec_data_type=0, z_axis_spec_data_type=0), mode="overwrite")
    with nptdms.TdmsWriter(tmp_path / "m.tdms") as w:
        w.write_segment([nptdms.ChannelObject("g", "acc", B,
                                              properties={"wf_increment": 1 / FS})])
    p = _toml(tmp_path, [
        dict(file="m.uff", column="acc", sensor=SENSOR, unit="m/s^2", name="u"),
        dict(file="m.tdms", column="g/acc", sensor=SENSOR, unit="m/s^2", name="t"),
    ])
    rec = read_measurement(load_measurement(p))
    np.testing.assert_allclose(rec.channels["u"].x, A, rtol=1e-6, atol=1e-6)  # ASCII 4-byte
    np.testing.assert_allclose(rec.channels["t"].x, B)
    assert rec.channels["u"].fs == pytest.approx(FS, rel=1e-6)
    assert rec.channels["t"].fs == pytest.approx(FS)


@pytest.mark.parametrize("suffix, module, label", [(".uff", "pyuff", "UFF"),
                                                    (".tdms", "nptdms", "TDMS")])
def test_optional_formats_bad_file_and_missing_extra(tmp_path, monkeypatch, suffix, module,
                                                     label):
    (tmp_path / f"m{suffix}").write_bytes(b"not a " + label.encode() + b" file\n")
    p = _toml(tmp_path, [dict(file=f"m{suffix}", column="acc", sensor=SENSOR,
                              unit="m/s^2", sample_rate=FS)])
    pytest.importorskip(module)
    with pytest.raises(MeasurementError) as e:
        read_measurement(load_measurement(p))
    _one_line(e, "channels[0].file", f"a readable {label} file")
    # without the extra (a None entry in sys.modules makes its import fail): the hint
    import sys

    monkeypatch.setitem(sys.modules, module, None)
    with pytest.raises(MeasurementError) as e:
        read_measurement(load_measurement(p))
    _one_line(e, "channels[0].file", f"'measure' extra for {label} files")


def test_clipped_channel_flagged(tmp_path):
    _csv(tmp_path, {"acc": np.clip(A, -0.8, 0.8), "acc2": A})
    p = _toml(tmp_path, [
        dict(file="meas.csv", column="acc", sensor=SENSOR, unit="m/s^2", sample_rate=FS),
        dict(file="meas.csv", column="acc2", sensor=SENSOR, unit="m/s^2", sample_rate=FS,
             full_scale=2.0),
    ])
    rec = read_measurement(load_measurement(p))
    assert rec.channels["acc"].clipped and rec.channels["acc"].clipped_fraction > 0.1
    assert not rec.channels["acc2"].clipped


def _one_line(exc, *parts):
    msg = str(exc.value)
    assert "\n" not in msg
    for part in parts:
        assert part in msg, msg


def test_bad_records(tmp_path):
    bad = A.copy()
    bad[17] = np.nan
    _csv(tmp_path, {"acc": bad, "ok": A})
    np.save(tmp_path / "short.npy", A[:1500])
    ch = dict(file="meas.csv", column="acc", sensor=SENSOR, unit="m/s^2", sample_rate=FS)
    with pytest.raises(MeasurementError) as e:
        read_measurement(load_measurement(_toml(tmp_path, [ch])))
    _one_line(e, "channels[0].column", "NaN", "sample 17")
    ok = dict(ch, column="ok")
    short = dict(file="short.npy", column=0, sensor=SENSOR, unit="m/s^2", sample_rate=FS,
                 name="short")
    with pytest.raises(MeasurementError) as e:
        read_measurement(load_measurement(_toml(tmp_path, [ok, short])))
    _one_line(e, "channels[1].column", "2000 samples", "1500")
    with pytest.raises(MeasurementError) as e:  # 2 s record, 0.25 Hz asked for
        read_measurement(load_measurement(_toml(tmp_path, [ok])), resolution_hz=0.25)
    _one_line(e, "measurement.resolution_hz", "0.5 Hz")
    read_measurement(load_measurement(_toml(tmp_path, [ok])), resolution_hz=0.5)


@pytest.mark.parametrize("change, parts", [
    ({"unit": "furlong"}, ["channels[0].unit", "furlong"]),
    ({"colour": "red"}, ["channels[0].colour", "no such key"]),
    ({"sample_rate": -5.0}, ["channels[0].sample_rate", "> 0"]),
    ({"file": "m.xlsx"}, ["channels[0].file", ".csv"]),
    ({"sensor": None}, ["channels[0].sensor", "required"]),
])
def test_bad_descriptions(tmp_path, change, parts):
    ch = dict(file="meas.csv", column="acc", sensor=SENSOR, unit="m/s^2", sample_rate=FS)
    ch.update(change)
    ch = {k: v for k, v in ch.items() if v is not None}
    with pytest.raises(MeasurementError) as e:
        load_measurement(_toml(tmp_path, [ch]))
    _one_line(e, *parts)


def test_bad_speed_and_sensor(tmp_path):
    _csv(tmp_path, {"acc": A})
    ch = dict(file="meas.csv", column="acc", sensor=SENSOR, unit="m/s^2", sample_rate=FS)
    with pytest.raises(MeasurementError) as e:
        load_measurement(_toml(tmp_path, [ch], meas=""))
    _one_line(e, "measurement.speed_rpm", "tachometer")
    with pytest.raises(MeasurementError) as e:
        load_measurement(_toml(tmp_path, [ch], meas='tachometer = "tach"'))
    _one_line(e, "measurement.tachometer", "tach")
    meas = load_measurement(_toml(tmp_path, [dict(ch, sensor="gear9.y", unit="m")]))
    with pytest.raises(MeasurementError) as e:
        check_sensors(meas, testbed())
    _one_line(e, "channels[0].sensor", "gear9.y")
    meas = load_measurement(_toml(tmp_path, [dict(ch, unit="N")]))  # force for acceleration
    with pytest.raises(MeasurementError) as e:
        check_sensors(meas, testbed())
    _one_line(e, "channels[0].unit", "acceleration", "m/s^2")

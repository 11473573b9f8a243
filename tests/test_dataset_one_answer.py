"""The dataset's noise-free record and the ``spectrum`` command give one answer for the mesh
lines of the same gearbox at the same operating point and sensor (the housing acceleration
proxy of the bearing nearest gear 1), within each route's own truncation error; the
dataset labels that error and whether its record holds whole common periods."""

from __future__ import annotations

import numpy as np

from models import load_gearbox
from models.description.gearbox import gearbox_from_dict, gearbox_to_dict
from validation.amm.model import build_amm
from validation.faults.steady import (
    HOUSING_MASS,
    diagnosis_gearbox,
    nearest_bearing,
    stiffness_series,
)
from validation.spectrum import predict_spectrum
from validation.sweep.dataset import clean_record, dataset_case, truncation_error

TESTBED = "models/testbed.toml"
N_PER_REV = 512


def _bin_lines(sig, freqs):
    """Amplitudes (m/s^2) of the lines at ``freqs`` (Hz) read from single FFT bins of a
    record of whole periods (no leakage, no window)."""
    x = sig.clean
    X = np.abs(np.fft.rfft(x)) * 2 / x.size
    df = sig.fs / x.size
    k = np.rint(np.asarray(freqs) / df).astype(int)
    assert np.allclose(k * df, freqs, rtol=0, atol=1e-9 * sig.fs), "a line between bins"
    return X[k]


def _scaled_mesh(gb, factor):
    """``gb`` with every mesh's mean stiffness (N/m) times ``factor``."""
    mean, _ = stiffness_series(build_amm(gb, 3, basis="modes", fix_motor=True), 0)
    d = gearbox_to_dict(gb)
    for m, k in zip(d["meshes"], mean, strict=True):
        m.setdefault("stiffness", {})["mean"] = factor * float(k)
    return gearbox_from_dict(d)


def test_record_mesh_lines_equal_spectrum_lines_on_the_testbed_law():
    # the testbed's own (sinusoidal) law; every mesh in contact as in the dataset
    g = diagnosis_gearbox(load_gearbox(TESTBED), stiffness_model=None)
    gear = g.meshes[0].driver
    name = f"{g.bearings[nearest_bearing(g, gear)].name}.housing_acceleration_z"
    sp = predict_spectrum(g, [name], housing_mass_kg=HOUSING_MASS, basis="modes",
                          fmax_hz=2000.0)
    assert sp.success, sp.message
    lines = [ln for ln in sp.sensors[name].lines
             if ln.mode is None and ln.origin.startswith("stage")
             and ln.amplitude > 1e-3 * max(x.amplitude for x in sp.sensors[name].lines)]
    assert len(lines) >= 4
    f = np.array([ln.frequency_hz for ln in lines])
    a_sp = np.array([ln.amplitude for ln in lines])

    def record(gbx, fmax):
        return clean_record(gbx, gear, 20, N_PER_REV, max_frequency_hz=fmax, direction=1)

    sig, trunc = record(g, 8000.0)
    fine, _ = record(g, 16000.0)
    a = _bin_lines(sig, f)
    # the dataset route's truncation, measured H vs 2H on the lines themselves
    err_h = np.max(np.abs(a / _bin_lines(fine, f) - 1))
    assert err_h <= max(trunc, 1e-9)  # the label bounds it
    # the spectrum's: its stiffness series of the sinusoid is exact and its harmonic
    # balance converged to sp.details['steady_state_error']; together a 1e-4 bound
    limit = 1e-4 + err_h + float(sp.details.get("steady_state_error") or 0.0)
    err = np.max(np.abs(a / a_sp - 1))
    assert err < limit, (err, limit, dict(zip(f, a / a_sp - 1, strict=True)))
    # negative control: a 5 % stiffer mesh in the dataset's route only
    stiff, _ = record(_scaled_mesh(g, 1.05), 8000.0)
    assert np.max(np.abs(_bin_lines(stiff, f) / a_sp - 1)) > 100 * limit


def test_truncation_label_estimates_the_pem_record_error():
    # the dataset's default PEM law converges slowly (pair changes); the label (H vs 2H)
    # against the error measured from a 64 kHz reference: within the 2H record's own error,
    # under 10 % of the label where the series converges (ratio of successive errors 0.3)
    g = diagnosis_gearbox(load_gearbox(TESTBED))
    gear = g.meshes[0].driver
    ref, _ = clean_record(g, gear, 5, N_PER_REV, max_frequency_hz=64000.0, direction=1)

    def actual(sig):
        return np.linalg.norm(sig.clean - ref.clean) / np.linalg.norm(ref.clean)

    labels = {}
    for fmax in (6000.0, 16000.0):
        sig, labels[fmax] = clean_record(g, gear, 5, N_PER_REV, max_frequency_hz=fmax,
                                         direction=1)
        assert abs(actual(sig) - labels[fmax]) < 0.15 * labels[fmax], (fmax, labels[fmax])
    assert labels[6000.0] > 0.3 > 0.01 > labels[16000.0]  # the coarse record says so
    # negative control: an estimate against the record itself (H vs H) misses the error
    sig, _ = clean_record(g, gear, 5, N_PER_REV, max_frequency_hz=16000.0, direction=1)
    assert not abs(actual(sig) - truncation_error(sig.clean, sig.clean)) < 0.15 * labels[16000.0]


def test_case_labels_its_period_and_truncation():
    gb = load_gearbox(TESTBED)
    whole = dataset_case(gb, revolutions=5, samples_per_revolution=256,
                         max_frequency_hz=3000.0, keep_signal=False)
    part = dataset_case(gb, revolutions=4, samples_per_revolution=256,
                        max_frequency_hz=3000.0, keep_signal=False)
    # 1710 rpm: gear 1 turns 5 times per common period (28.5 Hz over gcd 5.7 Hz)
    assert whole["period_revolutions"] == part["period_revolutions"] == 5
    assert whole["whole_periods"] and not part["whole_periods"]  # control: 4 revolutions
    assert whole["truncation_error"] > 0 and part["truncation_error"] > 0

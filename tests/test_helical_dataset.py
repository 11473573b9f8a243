"""``dataset`` sweeps and ``dataset-export`` on a helical description: the labels gain the
helix angle and the overlap ratio, the export an axial record whose mesh lines are the
spectrum command's; negative controls: another thrust bearing's lines, the spur twin."""

from __future__ import annotations

import math

import numpy as np
import pytest

from models import load_gearbox
from validation.bench.helical import HELICAL_EXAMPLE, spur_twin
from validation.faults.steady import HOUSING_MASS, diagnosis_gearbox
from validation.spectrum import predict_spectrum
from validation.sweep.batch import run_sweep
from validation.sweep.dataset import dataset_case, export

SWEEP = f"""
[sweep]
name = "helical"
analysis = "dataset"
model = "amm"
config = "{HELICAL_EXAMPLE}"
fault_type = "crack"
gear = "gear1"
revolutions = 20
samples_per_revolution = 1024
max_frequency_hz = 6000.0
noise_rms = 1.0e-9
[grid]
"sweep.fault_size" = [0.0]
"sweep.seed" = [3]
"""


def _line(x, fs, f):
    """Amplitude of the line at f (Hz) of a record of whole periods (one FFT bin)."""
    X = np.abs(np.fft.rfft(x)) * 2 / x.size
    return X[int(round(f / (fs / x.size)))]


@pytest.mark.slow  # ~10 s idle, the spectrum most of it
def test_export_axial_record_mesh_lines_equal_the_spectrum(tmp_path):
    h5py = pytest.importorskip("h5py")
    pq = pytest.importorskip("pyarrow.parquet")
    assert run_sweep(SWEEP, tmp_path / "out", workers=1, progress=False).n_failed == 0
    man = export(tmp_path / "out")
    assert {"helix_angle_deg", "overlap_ratio", "thrust_bearing"} <= set(man["columns"])
    row, = pq.read_table(tmp_path / "out" / "dataset" / "labels.parquet").to_pylist()
    gb = load_gearbox(HELICAL_EXAMPLE)
    g1 = gb.gear("gear1")
    # the overlap ratio's closed form b sin(beta) / (pi m_n), the common face width
    b = min(g1.face_width, gb.gear("gear2").face_width)
    eps = b * math.sin(math.radians(g1.helix_angle_deg)) / (math.pi * g1.normal_module)
    assert row["helix_angle_deg"] == g1.helix_angle_deg and abs(row["overlap_ratio"] - eps) \
        < 1e-12 and row["thrust_bearing"] == "input-motor-side"
    with h5py.File(tmp_path / "out" / "dataset" / "signals.h5", "r") as h5:
        xa = h5[row["case"]]["housing_acceleration_x"][()]
        xz = h5[row["case"]]["housing_acceleration"][()]
    fs = row["fs_hz"]
    names = ["input-far.housing_acceleration_z", "input-motor-side.housing_acceleration_x",
             "output-a.housing_acceleration_x"]
    sp = predict_spectrum(diagnosis_gearbox(gb), names, housing_mass_kg=HOUSING_MASS,
                          basis="modes", fmax_hz=2000.0)
    assert sp.success, sp.message

    def errors(name, x):
        return {round(ln.frequency_hz, 1): _line(x, fs, ln.frequency_hz) / ln.amplitude - 1
                for ln in sp.sensors[name].lines
                if ln.mode is None and ln.origin.startswith("stage")}

    radial = errors(names[0], xz)
    axial = errors(names[1], xa)
    # the two routes share the model; they differ in the PEM law's representation (the
    # spectrum's exact coefficients of the interpolant, the dataset's sampled series),
    # measured on the radial record of the same case: below 1 %, and the same in the axial
    # channel (the error is in the response, not the channel's rows)
    assert set(axial) == set(radial) and len(axial) >= 4
    assert max(abs(v) for v in radial.values()) < 0.01, radial
    assert all(abs(axial[f] - radial[f]) < 1e-3 for f in axial), (axial, radial)
    # negative control: the other thrust bearing's lines are not this record's
    wrong = errors(names[2], xa)
    assert max(abs(v) for v in wrong.values()) > 0.1, wrong


def test_spur_case_has_no_axial_record():
    # negative control of the labels: at beta = 0 no helical labels and no axial record
    spur = dataset_case(spur_twin(load_gearbox(HELICAL_EXAMPLE)), revolutions=5,
                        samples_per_revolution=256, max_frequency_hz=3000.0)
    assert "signal_x" not in spur and "overlap_ratio" not in spur

"""Labelled synthetic diagnosis datasets: the sweep analysis ``dataset`` and its export.

One sweep case = one gearbox description (speed ``operating.speed_rpm`` and load
``load.torque`` from the grid) and the options ``fault_type``, ``fault_size``, ``seed`` (and
``gear``, ``tooth``, ...; sweepable as ``sweep.<option>``).  :func:`dataset_case` computes
the housing acceleration proxy of the periodic steady state with seeded sensor noise
(:func:`validation.faults.steady.housing_signal`: force of the bearing nearest the faulty gear on
the housing over 10 kg, ideal anti-aliasing, white Gaussian noise of ``noise_rms``) and the
condition indicators of :mod:`validation.faults.indicators` for the faulty gear's shaft; the
result (labels, indicators, the signal) is the case's JSON file of the sweep (resume,
workers and Dask as for every sweep).  :func:`export` then writes, from a sweep directory:

``dataset/labels.parquet``   one row per finished case: ``case`` (hash), ``fault_type``,
                             ``fault_size``, ``gear``, ``tooth``, ``speed_rpm``,
                             ``load_torque``, ``seed``, ``rms``, ``kurtosis``, ``fm0``,
                             ``fm4``, ``na4``, ``m6a``, ``sideband_energy_ratio``,
                             ``sideband_level``, ``fs_hz``, ``n_samples``
``dataset/signals.h5``        ``/<case>/housing_acceleration`` (float64, m/s^2) with attrs
                             ``fs_hz``, ``shaft_hz``, ``teeth`` and the labels
``dataset/manifest.json``    files, their SHA-256, row count, columns and units, the sweep

Cases that differ only by ``seed`` (and ``noise_rms``) share the steady state: a worker
keeps the last few noise-free records (:func:`clean_signal`, keyed by the description and
the record's options) and adds each case's seeded noise to it, bit for bit the record
computed afresh; :func:`share_key` lets the sweep send such cases to one worker together.

``fault_size`` (SI) is the crack depth, the spall or chip width (lost face width, with
``length`` along the path of contact), the runout or pitch error amplitude; 0 gives the
healthy gearbox (labelled with the requested type and size 0).  ``missing`` ignores it
(1 = missing).  Needs the ``dataset`` extra (pyarrow, h5py) for :func:`export` only.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import tempfile
from pathlib import Path

import numpy as np

from floquet.resultstyle import ResultBunch
from models.description.gearbox import gearbox_to_dict
from validation.common.jsonify import canonical_json
from validation.faults.indicators import indicators
from validation.faults.steady import diagnosis_gearbox, housing_signal, with_noise

__all__ = ["FAULT_TYPES", "LABEL_COLUMNS", "dataset_case", "clean_signal", "share_key",
           "export", "DatasetCase"]

FAULT_TYPES = ("crack", "spall", "chipped", "missing", "runout", "pitch_error")
LABEL_COLUMNS = ("fault_type", "fault_size", "speed_rpm", "load_torque", "seed", "rms",
                 "kurtosis", "fm0", "fm4", "na4", "m6a", "sideband_energy_ratio")
UNITS = {"fault_size": "m (crack depth, lost width, amplitude; 1 for missing)",
         "speed_rpm": "rpm (motor)", "load_torque": "N m (output)", "rms": "m/s^2",
         "sideband_level": "m/s^2", "fs_hz": "Hz"}
#: Noise-free records kept per process (:func:`clean_signal`).
CACHE_SIZE = 2
_CACHE: dict = {}
#: Options that change only the noise of a record, not its steady state.
NOISE_OPTIONS = ("seed", "noise_rms")


def _fault(fault_type, fault_size, gear, tooth, length):
    if fault_type not in FAULT_TYPES:
        raise ValueError(f"fault_type = {fault_type!r}: expected one of "
                         f"{', '.join(FAULT_TYPES)}")
    if isinstance(fault_size, bool) or not isinstance(fault_size, int | float) \
            or not math.isfinite(fault_size) or fault_size < 0:
        raise ValueError(f"fault_size = {fault_size!r}: expected a number >= 0 (m)")
    if fault_size == 0:
        return []
    f = dict(gear=gear, type=fault_type, tooth=int(tooth))
    if fault_type == "crack":
        f["depth"] = float(fault_size)
    elif fault_type in ("spall", "chipped"):
        f.update(width=float(fault_size), length=float(length))
    elif fault_type in ("runout", "pitch_error"):
        f["amplitude"] = float(fault_size)
    return [f]


class DatasetCase(ResultBunch):
    """One labelled case of :func:`dataset_case`: the labels, the steady state's status, the
    indicators of :func:`validation.faults.indicators.indicators` and (when kept) ``signal``,
    the noisy housing acceleration (m/s^2)."""

    UNITS = {"fault_size": "m", "speed_rpm": "rpm", "load_torque": "N m", "noise_rms": "m/s^2",
             "fs_hz": "Hz", "shaft_hz": "Hz", "signal": "m/s^2"}
    DESCRIPTIONS = {"signal": "housing acceleration with sensor noise"}


def dataset_case(gb, fault_type: str = "crack", fault_size: float = 0.0, gear: str | None = None,
                 tooth: int = 0, seed: int = 0, noise_rms: float = 0.01, revolutions: int = 20,
                 samples_per_revolution: int = 1024, length: float = 1.0e-3,
                 max_frequency_hz: float = 16000.0, direction: int = 1,
                 keep_signal: bool = True, model: str = "amm") -> DatasetCase:
    """One labelled case (see the module docstring); a JSON-ready mapping.  Only the AMM model
    (``model = "amm"``, the ``modes`` basis, 3 per plane) computes the steady state."""
    if model != "amm":
        raise ValueError(f"model = {model!r}: the dataset analysis supports 'amm' only")

    gear = gear or gb.meshes[0].driver
    g = diagnosis_gearbox(gb, _fault(fault_type, fault_size, gear, tooth, length))
    sig = with_noise(clean_signal(g, gear, int(revolutions), int(samples_per_revolution),
                                  max_frequency_hz=float(max_frequency_hz),
                                  direction=int(direction)),
                     float(noise_rms), int(seed))
    ind = indicators(sig.x, sig.fs, sig.shaft_hz, sig.teeth, sig.samples_per_revolution)
    out = {
        "fault_type": fault_type, "fault_size": float(fault_size), "gear": gear,
        "tooth": int(tooth), "speed_rpm": float(gb.operating.speed_rpm),
        "load_torque": float(gb.load.torque), "seed": int(seed),
        "noise_rms": float(noise_rms), "fs_hz": float(sig.fs), "shaft_hz": float(sig.shaft_hz),
        "teeth": int(sig.teeth), "n_samples": int(sig.x.size),
        "steady_state_ok": bool(sig.response.success),
        "steady_state_message": sig.response.message,
    }
    out.update({k: float(v) for k, v in ind.items()})
    if not sig.response.success:
        raise RuntimeError(f"dataset case: steady state not converged: {sig.response.message}")
    if keep_signal:
        out["signal"] = sig.x
    return DatasetCase(out)


def clean_signal(g, gear: str, revolutions: int, samples_per_revolution: int,
                 max_frequency_hz: float, direction: int):
    """:func:`validation.faults.steady.housing_signal` of the diagnosis gearbox ``g`` without
    noise, from this process's cache when the same description and options were asked
    for last (the last :data:`CACHE_SIZE` are kept); :func:`validation.faults.steady.with_noise`
    then gives the record of a seed, the same bits as ``housing_signal`` with that seed."""
    key = hashlib.sha256(canonical_json([gearbox_to_dict(g), gear, revolutions,
                                         samples_per_revolution, max_frequency_hz,
                                         direction]).encode()).hexdigest()
    sig = _CACHE.pop(key, None)
    if sig is None:
        sig = housing_signal(g, gear, revolutions, samples_per_revolution, noise_rms=0.0,
                             seed=0, max_frequency_hz=max_frequency_hz, direction=direction)
    _CACHE[key] = sig  # most recent last
    while len(_CACHE) > CACHE_SIZE:
        _CACHE.pop(next(iter(_CACHE)))
    return sig


def share_key(task: dict) -> str:
    """Cases of a sweep (:meth:`validation.sweep.file.Case.task`) with the same key share
    a steady state (they differ only by :data:`NOISE_OPTIONS`)."""
    opts = {k: v for k, v in task["options"].items() if k not in NOISE_OPTIONS}
    return hashlib.sha256(canonical_json([task["base"], task["grid"], task["model"],
                                          task["analysis"], opts]).encode()).hexdigest()


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def export(sweep_dir, out=None) -> dict:
    """Write ``labels.parquet``, ``signals.h5`` and ``manifest.json`` from the finished
    ``dataset`` cases of a sweep directory into ``out`` (default ``<sweep_dir>/dataset``),
    each file written to a temporary name and renamed.  Returns the manifest."""
    import h5py
    import pyarrow as pa
    import pyarrow.parquet as pq

    sweep_dir = Path(sweep_dir)
    out = Path(out) if out is not None else sweep_dir / "dataset"
    cases = sorted((sweep_dir / "cases").glob("*.json"))
    rows, signals = [], {}
    for p in cases:
        rec = json.loads(p.read_text())
        res = rec.get("result") or {}
        if rec.get("status", "done") not in ("done", "ok", "finished") and not res:
            continue
        if "signal" not in res or "fault_type" not in res:
            continue
        name = p.stem
        row = {"case": name}
        for k in (*LABEL_COLUMNS, "gear", "tooth", "sideband_level", "fs_hz", "n_samples",
                  "noise_rms", "shaft_hz", "teeth"):
            row[k] = res.get(k)
        rows.append(row)
        signals[name] = (np.asarray(res["signal"], float), row)
    if not rows:
        raise ValueError(f"sweep_dir = {str(sweep_dir)!r}: expected finished 'dataset' cases "
                         "in cases/*.json")
    out.mkdir(parents=True, exist_ok=True)
    table = pa.Table.from_pylist(rows)

    def atomic(name, write):
        fd, tmp = tempfile.mkstemp(prefix=f".{name}.", dir=out)
        os.close(fd)
        try:
            write(tmp)
            os.replace(tmp, out / name)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise

    atomic("labels.parquet", lambda tmp: pq.write_table(table, tmp))

    def write_h5(tmp):
        with h5py.File(tmp, "w") as h5:
            for name, (x, row) in signals.items():
                grp = h5.create_group(name)
                ds = grp.create_dataset("housing_acceleration", data=x, compression="gzip")
                ds.attrs["units"] = "m/s^2"
                for k, v in row.items():
                    if v is not None:
                        ds.attrs[k] = v

    atomic("signals.h5", write_h5)
    spec = sweep_dir / "sweep.json"
    manifest = {
        "rows": len(rows),
        "columns": table.column_names,
        "units": UNITS,
        "files": {n: {"sha256": _sha256(out / n), "bytes": (out / n).stat().st_size}
                  for n in ("labels.parquet", "signals.h5")},
        "signal": "housing acceleration proxy (bearing force / 10 kg), steady state + noise",
        "sweep": json.loads(spec.read_text()) if spec.exists() else None,
    }
    atomic("manifest.json", lambda tmp: Path(tmp).write_text(json.dumps(manifest, indent=2)))
    return manifest

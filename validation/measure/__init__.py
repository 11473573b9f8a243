"""Measurements: description, readers, signal processing, compare and identify."""

from .compare import compare_record, predict_lines
from .description import Channel, Measurement, MeasurementError, load_measurement
from .identify import IdentifyError, identify, make_parameters
from .readers import Record, read_measurement
from .sensors import check_sensors, sensor_catalogue
from .signal import find_peaks, find_resonances, welch_psd
from .targets import load_targets

__all__ = [
    "Channel",
    "IdentifyError",
    "Measurement",
    "MeasurementError",
    "Record",
    "check_sensors",
    "compare_record",
    "find_peaks",
    "find_resonances",
    "identify",
    "load_measurement",
    "load_targets",
    "make_parameters",
    "predict_lines",
    "read_measurement",
    "sensor_catalogue",
    "welch_psd",
]

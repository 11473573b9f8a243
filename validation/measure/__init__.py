"""Measurements: description, readers, signal processing, compare and identify."""

from validation.measure.compare import compare_record, predict_lines
from validation.measure.description import Channel, Measurement, MeasurementError, load_measurement
from validation.measure.identify import IdentifyError, identify, make_parameters
from validation.measure.readers import Record, read_measurement
from validation.measure.sensors import check_sensors, sensor_catalogue
from validation.measure.signal import find_lines, find_resonances, welch_psd
from validation.measure.targets import load_targets

__all__ = [
    "Channel",
    "IdentifyError",
    "Measurement",
    "MeasurementError",
    "Record",
    "check_sensors",
    "compare_record",
    "find_lines",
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

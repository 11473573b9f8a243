"""Measurements: description, readers, signal processing, compare and identify."""

from .description import Channel, Measurement, MeasurementError, load_measurement
from .readers import Record, read_measurement
from .sensors import check_sensors, sensor_catalogue

__all__ = [
    "Channel",
    "Measurement",
    "MeasurementError",
    "Record",
    "check_sensors",
    "load_measurement",
    "read_measurement",
    "sensor_catalogue",
]

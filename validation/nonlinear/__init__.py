"""Nonlinear backlash dynamics of the gearbox and its Exudyn cross-check."""

from validation.nonlinear.gearbox import (
    cmd_nonlinear,
    gearbox_system,
    nonlinear_data,
    parse_speeds,
    plot_nonlinear,
    register,
)

__all__ = [
    "gearbox_system",
    "nonlinear_data",
    "parse_speeds",
    "register",
    "cmd_nonlinear",
    "plot_nonlinear",
]

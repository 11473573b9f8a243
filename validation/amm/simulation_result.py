"""The result of a time integration of the AMM gearbox model, and its error type.

:class:`SimulationResult` holds the time series on the output grid (coordinates, mesh
deflections and forces, phases, the nominal motor speed) with their units, their tables
and plots (:class:`floquet.resultstyle.ResultStyle`); :class:`SimulationError` is raised by
:func:`validation.amm.simulate.simulate` when the integration fails or diverges.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from floquet.resultstyle import Quantity, ResultStyle, figure_axes

__all__ = ["SimulationError", "SimulationResult"]


class SimulationError(RuntimeError):
    """The integration failed or diverged; the message says where and why."""


_SIM_ARRAYS = ("t", "x", "v", "u_mesh", "f_mesh", "phase", "motor_speed_rpm")
_SIM_SCALARS = ("success", "message", "method", "nfev", "njev", "nlu", "n_steps",
                "n_restarts", "wall_time")
_SIM_OPTIONAL = ("te_mesh",)


def _dof_unit(name: str, rate: bool = False) -> str:
    base = "rad" if name.startswith("theta.") else "m"
    return f"{base}/s" if rate else base


@dataclass(frozen=True, repr=False, eq=False)
class SimulationResult(ResultStyle):
    """Time series on a uniform output grid.

    Attributes
    ----------
    t : (n_t,) array
        Output times (s).
    x, v : (n_t, n) arrays
        Vibration coordinates (rad or Ritz coordinates in m) and their rates, order
        ``dof_names``.
    u_mesh : (n_t, n_mesh) array
        Mesh deflections along the lines of action (m), compression positive.
    f_mesh : (n_t, n_mesh) array
        Mesh forces F = k f(u) + c f(u') (N), Eq. 12.
    phase : (n_t, n_mesh) array
        Mesh phases (cycles).
    motor_speed_rpm : (n_t,) array
        Nominal motor speed.
    dof_names, mesh_names : tuple of str
    success : bool
        Always True for a returned result (failures raise :class:`SimulationError`).
    message : str
    method : str
    nfev, njev, nlu, n_steps : int
        Solver statistics: right-hand sides, Jacobians, LU decompositions, accepted steps.
    n_restarts : int
        Restarts at stiffness level switches and speed-profile corners.
    wall_time : float
        Wall-clock time of the integration (s).
    te_mesh : (n_t, n_mesh) array or None
        Unloaded transmission error of the faults (m, :mod:`models.gears.transmission_error`);
        None without runout or pitch errors.
    faults : tuple of str
        The faults applied, one line each (:func:`models.gears.transmission_error.
        describe_faults`); empty when healthy.
    """

    t: np.ndarray
    x: np.ndarray
    v: np.ndarray
    u_mesh: np.ndarray
    f_mesh: np.ndarray
    phase: np.ndarray
    motor_speed_rpm: np.ndarray
    dof_names: tuple[str, ...]
    mesh_names: tuple[str, ...]
    success: bool
    message: str
    method: str
    nfev: int
    njev: int
    nlu: int
    n_steps: int
    n_restarts: int
    wall_time: float
    te_mesh: np.ndarray | None = None
    faults: tuple[str, ...] = ()

    def dof(self, name: str) -> np.ndarray:
        """Time series (n_t,) of one DOF by name."""
        return self.x[:, self.dof_names.index(name)]

    @property
    def simulated_per_wall(self) -> float:
        """Simulated seconds per wall-clock second."""
        return float(self.t[-1] - self.t[0]) / max(self.wall_time, 1e-12)

    # ------------------------------------------------------------- result style
    def _summary(self) -> str:
        t = self.t
        dt = float(t[1] - t[0]) if t.size > 1 else float("nan")
        rpm = self.motor_speed_rpm
        speed = (f"{rpm[0]:.5g} rpm" if np.ptp(rpm) == 0 else
                 f"{rpm.min():.5g}-{rpm.max():.5g} rpm")
        faults = f", faults: {'; '.join(self.faults)}" if self.faults else ""
        return (f"{t[-1] - t[0]:.4g} s at {speed}, {t.size} samples (dt {dt:.3g} s), "
                f"{len(self.dof_names)} DOF, meshes {', '.join(self.mesh_names)}, "
                f"{self.method}, {self.n_steps} steps in {self.wall_time:.3g} s wall{faults}")

    def _quantities(self):
        extra = {} if self.te_mesh is None else {
            "te_mesh": Quantity(self.te_mesh, "m", "unloaded transmission error of the "
                                "faults")}
        return {**self._base_quantities(), **extra}

    def _base_quantities(self):
        return {
            "t": Quantity(self.t, "s", "output times"),
            "x": Quantity(self.x, "rad or m", "vibration coordinates (theta.*: rad; Ritz "
                          "coordinates: m)"),
            "v": Quantity(self.v, "rad/s or m/s", "rates of x"),
            "u_mesh": Quantity(self.u_mesh, "m", "mesh deflection along the line of action"),
            "f_mesh": Quantity(self.f_mesh, "N", "mesh force"),
            "phase": Quantity(self.phase, "cycles", "mesh phase"),
            "motor_speed_rpm": Quantity(self.motor_speed_rpm, "rpm", "nominal motor speed"),
        }

    def _columns(self):
        cols = {}
        for j, d in enumerate(self.dof_names):
            cols[f"x.{d}"] = Quantity(self.x[:, j], _dof_unit(d))
        for j, d in enumerate(self.dof_names):
            cols[f"v.{d}"] = Quantity(self.v[:, j], _dof_unit(d, rate=True))
        keys = (("u_mesh", "m"), ("f_mesh", "N"), ("phase", "cycles"))
        if self.te_mesh is not None:
            keys += (("te_mesh", "m"),)
        for key, unit in keys:
            for j, m in enumerate(self.mesh_names):
                cols[f"{key}.{m}"] = Quantity(getattr(self, key)[:, j], unit)
        cols["motor_speed_rpm"] = Quantity(self.motor_speed_rpm, "rpm")
        return ("t", Quantity(self.t, "s")), cols

    def _metadata(self):
        md = {k: getattr(self, k) for k in _SIM_SCALARS}
        md["dof_names"] = list(self.dof_names)
        md["mesh_names"] = list(self.mesh_names)
        md["dof_units"] = [_dof_unit(d) for d in self.dof_names]
        md["faults"] = list(self.faults)
        return md

    @classmethod
    def _from_saved(cls, arrays, meta):
        md = meta["metadata"]
        return cls(**{k: arrays[k] for k in _SIM_ARRAYS},
                   **{k: arrays[k] for k in _SIM_OPTIONAL if k in arrays},
                   dof_names=tuple(md["dof_names"]), mesh_names=tuple(md["mesh_names"]),
                   faults=tuple(md.get("faults", ())),
                   **{k: md[k] for k in _SIM_SCALARS})

    def plot(self, ax=None, dofs=()):
        """Mesh deflection (µm), mesh force (N) and motor speed (rpm) against time (s).

        ``dofs``: DOF names to add in a panel of their own (rad or m, by name).  ``ax``:
        as many axes as panels (default: a new figure).  Returns the figure.
        """
        panels = 3 + bool(dofs)
        fig, axes = figure_axes(ax, nrows=panels)
        for j, m in enumerate(self.mesh_names):
            axes[0].plot(self.t, self.u_mesh[:, j] * 1e6, lw=0.8, label=m)
            axes[1].plot(self.t, self.f_mesh[:, j], lw=0.8, label=m)
        axes[0].set_ylabel("mesh deflection (µm)")
        axes[1].set_ylabel("mesh force (N)")
        for a in axes[:2]:
            a.legend(title="mesh", fontsize="small", loc="upper right")
        axes[2].plot(self.t, self.motor_speed_rpm, "k", lw=1)
        axes[2].set_ylabel("motor speed (rpm)")
        lo, hi = float(self.motor_speed_rpm.min()), float(self.motor_speed_rpm.max())
        pad = max(0.05 * (hi - lo), 0.01 * max(abs(hi), 1.0))
        axes[2].set_ylim(lo - pad, hi + pad)
        if dofs:
            units = {_dof_unit(d) for d in dofs}
            for d in dofs:
                axes[3].plot(self.t, self.dof(d), lw=0.8, label=d)
            axes[3].set_ylabel(f"coordinate ({' or '.join(sorted(units))})")
            axes[3].legend(fontsize="small", loc="upper right")
        for a in axes:
            a.grid(True, alpha=0.3)
        axes[-1].set_xlabel("time (s)")
        axes[-1].set_xlim(self.t[0], self.t[-1])
        title = f"Simulation: {self._summary().split(', meshes')[0]}"
        title += ("\nfaults: " + "; ".join(self.faults)) if self.faults else ", healthy"
        axes[0].set_title(title, fontsize="medium")
        return fig

"""The signal at a transducer fixed on the ring / housing of a planetary stage.

Each planet's ring-planet mesh force reaches a transducer fixed on the ring (or the housing
around it) through a path whose strength depends on the planet's angular distance to the
transducer: strong when the planet passes under it, weak when the planet is on the far side.
McFadden & Smith (1985) model this by a window of that distance and explain with it the
asymmetric planet-pass sidebands about the mesh frequency and the missing mesh-frequency line;
Inalpolat & Kahraman (2009) use the same construction with a window of stated width:

- P. D. McFadden, J. D. Smith (1985), "An explanation for the asymmetry of the modulation
  sidebands about the tooth meshing frequency in epicyclic gear vibration", Proc. IMechE
  Part C 199(1), 65-70;
- M. Inalpolat, A. Kahraman (2009), "A theoretical and experimental investigation of
  modulation sidebands of planetary gear sets", J. Sound Vib. 323, 677-696.

The model here (a stated choice, not either paper's exact window):

``a(t) = sum_n T(phi_n(t)) F_rn(t)``, ``phi_n(t) = theta_c(t) + psi_n - theta_s``,

- ``F_rn(t)`` (N): the ring-planet mesh force of planet n (compression positive,
  ``k_rn(t) d_rn(t)`` of :mod:`models.core.planetary`), in the carrier frame;
- ``theta_c(t) = 2 pi f_c t`` the carrier angle in the fixed frame (planet 0 at angle 0 at
  ``t = 0``; ``f_c = 0`` for a star stage, whose planets do not pass the transducer),
  ``psi_n`` the planet angles, ``theta_s`` the transducer angle, all in the sense of the
  planet angles (counter-clockwise in the lumped model);
- ``T(phi) = w(phi) g(phi)``: the Hann (raised-cosine) window of full width ``W``,
  ``w(phi) = (1 + cos(2 pi phi / W)) / 2`` for ``|phi| < W / 2`` (phi wrapped to
  ``(-pi, pi]``), 0 elsewhere, times the projection ``g`` of the mesh force on the ring onto
  the transducer's direction: the force of mesh n on the ring acts along
  ``-e(psi_n + alpha_r)`` (``e(a) = (-sin a, cos a)``, the line of action of
  :mod:`models.core.planetary`), so along the transducer's radial direction
  ``g = sin(phi + alpha_r)``, along its tangential (counter-clockwise) direction
  ``g = -cos(phi + alpha_r)``, and ``g = 1`` for ``"line_of_action"`` (the windowed mesh
  force itself, McFadden & Smith's scalar model).

So ``a(t)`` is a force (N) along the transducer's direction: the part of the ring-mesh forces
the transducer's path carries. An accelerometer behind a flat (frequency-independent)
transfer sees it times a constant the lumped model does not give (the housing's effective
mass); that constant is left out, and the signal is reported in N.

Fourier series: ``T(phi) = sum_m c_m exp(i m phi)`` with the closed form of
:func:`window_coefficients`; with ``F_rn(t) = sum_h F_nh exp(2 pi i h f_m t)`` the line at
``m f_c + h f_m`` is ``c_m sum_n exp(i m (psi_n - theta_s)) F_nh`` (:func:`line_coefficients`).
With identical, equally spaced planets ``F_nh = F_0h exp(i h Z_r psi_n)`` (ring held; the
ring-mesh phases of :mod:`models.gears.planetary_phasing`), the planet sum is
``N`` when ``m + h Z_r`` is a multiple of N and 0 otherwise: only multiples of the
planet-pass frequency ``N f_c`` survive, and the mesh line itself (``m = 0``, ``h = 1``)
only when ``Z_r / N`` is an integer (McFadden & Smith).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

__all__ = ["DIRECTIONS", "TransducerWindow", "window", "transfer", "window_coefficients",
           "planet_distances", "sensor_signal", "line_coefficients", "static_weights"]

#: Directions of the transducer: radial and tangential (counter-clockwise) at its angle, or
#: the ring-mesh force along its line of action (no projection).
DIRECTIONS = ("radial", "tangential", "line_of_action")


@dataclass(frozen=True)
class TransducerWindow:
    """A transducer on the ring / housing and its window (module docstring).

    Attributes
    ----------
    angle : float
        ``theta_s`` (rad), from planet 0's position at ``t = 0`` in the sense of the planet
        angles.
    width : float
        Full width ``W`` (rad) of the Hann window, ``0 < W <= 2 pi``.
    direction : str
        One of :data:`DIRECTIONS`.
    alpha_r : float
        Ring-planet (working) pressure angle (rad), for the projection.
    flank : int
        The loaded flanks (:class:`models.core.planetary.LumpedPlanetary`): +1 the force on
        the ring along ``-e(psi_n + alpha_r)``; -1 (carrier or ring driving) along
        ``+e(psi_n - alpha_r)``, the projection ``-g(phi; -alpha_r)``.
    """

    angle: float
    width: float
    direction: str = "radial"
    alpha_r: float = 0.0
    flank: int = 1

    def __post_init__(self):
        if not 0.0 < self.width <= 2 * math.pi + 1e-12:
            raise ValueError(f"transducer.width: {self.width!r} rad; expected 0 < W <= 2 pi")
        if self.direction not in DIRECTIONS:
            raise ValueError(f"transducer.direction: {self.direction!r}; expected one of "
                             f"{', '.join(DIRECTIONS)}")
        if self.flank not in (1, -1):
            raise ValueError(f"transducer.flank: {self.flank!r}; expected +1 or -1")


def _wrap(phi):
    """Angles wrapped to ``(-pi, pi]``."""
    return np.pi - np.mod(np.pi - np.asarray(phi, float), 2 * np.pi)


def window(phi, width: float) -> np.ndarray:
    """The Hann window ``w(phi)`` of full width ``width`` (rad), periodic in ``2 pi``.

    Parameters
    ----------
    phi : array_like
        Angular distance planet - transducer (rad), any shape.
    width : float
        ``W`` (rad).

    Returns
    -------
    ndarray, the shape of ``phi`` (-)
    """
    p = _wrap(phi)
    return np.where(np.abs(p) < width / 2, 0.5 * (1.0 + np.cos(2 * np.pi * p / width)), 0.0)


def _projection(phi, tw: TransducerWindow):
    if tw.direction == "line_of_action":
        return np.ones_like(np.asarray(phi, float))
    if tw.flank == -1:  # the other flanks' line: -g(phi; -alpha_r)
        return -_projection(phi, dataclasses.replace(tw, alpha_r=-tw.alpha_r, flank=1))
    if tw.direction == "radial":
        return np.sin(np.asarray(phi, float) + tw.alpha_r)
    return -np.cos(np.asarray(phi, float) + tw.alpha_r)


def transfer(phi, tw: TransducerWindow) -> np.ndarray:
    """``T(phi) = w(phi) g(phi)`` (-): window times projection (module docstring)."""
    return window(phi, tw.width) * _projection(phi, tw)


def window_coefficients(m, tw: TransducerWindow) -> np.ndarray:
    """Exact Fourier coefficients ``c_m = (1/2 pi) int T(phi) exp(-i m phi) dphi``.

    On ``|phi| < W/2`` the transfer is a sum of exponentials ``a_j exp(i kappa_j phi)``
    (``kappa`` in ``{0, +-2 pi / W}``, shifted by ``+-1`` with the projection), and
    ``int_{-W/2}^{W/2} exp(i nu phi) dphi = W sinc(nu W / 2 pi)``.

    Parameters
    ----------
    m : array_like of int
        Harmonic orders of the planet angle.
    tw : TransducerWindow

    Returns
    -------
    complex ndarray, the shape of ``m``
    """
    if tw.flank == -1 and tw.direction != "line_of_action":  # -g(phi; -alpha_r)
        return -window_coefficients(m, dataclasses.replace(tw, alpha_r=-tw.alpha_r, flank=1))
    m = np.asarray(m, float)
    k = 2 * np.pi / tw.width
    hann = ((0.5, 0.0), (0.25, k), (0.25, -k))
    if tw.direction == "line_of_action":
        proj = ((1.0 + 0j, 0.0),)
    elif tw.direction == "radial":  # sin(phi + a) = (e^{i(phi+a)} - e^{-i(phi+a)}) / 2i
        e = np.exp(1j * tw.alpha_r)
        proj = ((e / 2j, 1.0), (-np.conj(e) / 2j, -1.0))
    else:  # -cos(phi + a)
        e = np.exp(1j * tw.alpha_r)
        proj = ((-e / 2, 1.0), (-np.conj(e) / 2, -1.0))
    c = np.zeros(m.shape, complex)
    for a, ka in hann:
        for b, kb in proj:
            nu = ka + kb - m
            c += a * b * tw.width * np.sinc(nu * tw.width / (2 * np.pi))
    return c / (2 * np.pi)


def planet_distances(t, carrier_hz: float, psi, theta_s: float) -> np.ndarray:
    """``phi_n(t) = 2 pi f_c t + psi_n - theta_s`` (rad), shape (N, nt)."""
    t = np.atleast_1d(np.asarray(t, float))
    return 2 * np.pi * carrier_hz * t[None, :] + np.asarray(psi, float)[:, None] - theta_s


def sensor_signal(t, ring_forces, psi, carrier_hz: float, tw: TransducerWindow) -> np.ndarray:
    """The transducer signal ``a(t) = sum_n T(phi_n(t)) F_rn(t)`` (N) in the time domain.

    Parameters
    ----------
    t : array_like, shape (nt,)
        Times (s); planet 0 at angle 0 at ``t = 0``.
    ring_forces : array_like, shape (N, nt)
        Ring-planet mesh forces ``F_rn(t)`` (N), compression positive.
    psi : array_like, shape (N,)
        Planet angles (rad).
    carrier_hz : float
        Carrier speed in the fixed frame (Hz; 0 for a star stage).
    tw : TransducerWindow

    Returns
    -------
    ndarray, shape (nt,)
    """
    phi = planet_distances(t, carrier_hz, psi, tw.angle)
    return np.sum(transfer(phi, tw) * np.asarray(ring_forces, float), axis=0)


def line_coefficients(force_coefficients, mesh_harmonics, psi, tw: TransducerWindow,
                      mesh_order: int, orders):
    """Two-sided complex coefficients of the transducer signal at ``k f_c`` (exact).

    For a stage whose mesh frequency is ``mesh_order`` times the carrier frequency (ring held:
    ``Z_r``), the line ``k f_c`` collects ``c_m sum_n exp(i m (psi_n - theta_s)) F_nh`` over
    ``k = m + h mesh_order``.

    Parameters
    ----------
    force_coefficients : complex array_like, shape (N, nh)
        ``F_nh``: coefficients of ``F_rn(t) = sum_h F_nh exp(2 pi i h f_m t)`` (N).
    mesh_harmonics : int array_like, shape (nh,)
        The ``h`` of the columns (contiguous ``-H..H``).
    psi : array_like, shape (N,)
    tw : TransducerWindow
    mesh_order : int
        ``f_m / f_c``.
    orders : int array_like, shape (nk,)
        The carrier orders ``k`` wanted.

    Returns
    -------
    (total, parts) : complex ndarray (nk,), complex ndarray (nk, nh)
        The coefficient of each line and its part from each mesh harmonic ``h``.
    """
    F = np.asarray(force_coefficients, complex)
    h = np.asarray(mesh_harmonics, int)
    k = np.asarray(orders, int)
    psi = np.asarray(psi, float)
    m = k[:, None] - h[None, :] * int(mesh_order)  # (nk, nh)
    c = window_coefficients(m, tw)
    ph = np.exp(1j * m[:, :, None] * (psi[None, None, :] - tw.angle))  # (nk, nh, N)
    parts = c * np.einsum("khn,nh->kh", ph, F)
    return parts.sum(axis=1), parts


def static_weights(psi, tw: TransducerWindow) -> np.ndarray:
    """``T(psi_n - theta_s)``, shape (N,): the fixed weights of a star stage's planets."""
    return transfer(np.asarray(psi, float) - tw.angle, tw)

"""Rotor excitations (unbalance, misalignment, bent shaft) on the Exudyn models.

The forces are those of :func:`models.core.rotor_loads.rotor_excitations`: each a force
(and moment) turning with its shaft at shaft order ``k``, ``f(t) = Re(F_hat exp(2 pi i nu
t))`` on the generalized coordinates, ``nu = k |Omega_s|`` (Hz), ``t = 0`` at motor angle 0,
``F_hat = F exp(i s phi) (r_y - i s r_z)`` (``s`` the shaft's spin sense, ``phi`` the item's
phase from +Y towards +Z).  A model's rotor loads are one ``ObjectGenericODE2`` (zero mass
and stiffness) over the nodes they act on, whose Python ``forceUserFunction`` returns ``sum
Re(F_hat exp(i w t))``: one Python call per residual for all of them; its
``jacobianUserFunction`` is zero, so linearisations and the static start are those without
the loads.  An element rather than ``mbs.AddLoad``: the static start
(:func:`models.exudyn.static.static_initial_state`) reads the system's loads as coordinate
loads.

Modal shafts: the Exudyn coordinates are the AMM layout's (:func:`models.core.ritz.
ritz_layout` on the model's bases), so ``F_hat`` is the core's, mapped coordinate by
coordinate onto the nodes; the bow enters as its elastic force ``K_s q_b(t)`` on the Ritz
coordinates, exactly as in the AMM.

Beam and ANCF shafts (:class:`NodeLayout`: the layout rows over the shaft nodes'
coordinates, through the model's point map).  Both elements interpolate positions and section
rotations linearly between their two nodes, so a point force at a station between nodes is
shared linearly between them (its consistent nodal load); at a node it loads that node.
Forces act on the nodes' position coordinates (exact).  Moments (the misalignment's, the
bow's) are global moment vectors ``M = (0, M_y, M_z)``, turned into the generalized forces
of the node's current rotation in the user function: ``G^T M`` on the beam's Tait-Bryan node
(``omega = G psi_t``, ``R = Rx(psi_0) Ry(psi_1) Rz(psi_2)``), and ``(M x r_y, M x r_z)`` on
the ANCF node's slope vectors (the virtual work of ``M`` on a rigid rotation of the section,
to second order in the tilts).  About the reference these are the point map's
small-rotation rows; under the static wind-up (0.04 rad at the testbed's load) the moment
keeps its direction in the housing frame instead of turning with the section.

The bow on beam and ANCF shafts is the discretized bent shaft.  A shaft whose stress-free
shape is ``w_b = delta sin(pi x / L)`` stores ``1/2 int EI (kappa - w_b'')^2 dx``, so the bow
is the force ``int EI w_b'' d(kappa) dx``.  Both elements have one curvature per element
from their nodes' section rotations, ``kappa_e = (psi_2 - psi_1) / l_e``, so the force is the
nodal moments ``-EI kappa_b,e`` and ``+EI kappa_b,e`` at each element's first and second
node, ``kappa_b,e = (w_b'(x_2) - w_b'(x_1)) / l_e`` the element's mean bow curvature (the
exact integral): an initial curvature per element (:func:`bow_nodal_moments`), with no
initial shear strain (the bent shape has none).  Chosen over the shaft's stiffness matrix
times the bow's nodal displacements and slopes because it needs only ``E I`` and the nodes
while the model is built (the elements' stiffness is Exudyn's, known after assembly), and
over the distributed load ``EI w_b''''`` with its end shears, which does the same work only
after integrating by parts in the continuum.  On its bearings alone the chain's static
shape is the bow less its line through the two bearings, to O(l_e^2)
(``tests/test_rotor_exudyn_beam.py`` measures it at 8 and 16 elements).  Units: N, N m, m,
s.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from models.core.gyroscopic import motor_spin, shaft_spin_rates
from models.core.ritz import ritz_layout
from models.core.rotor_loads import RotorExcitation, rotor_excitations
from models.description.gearbox import Gearbox

__all__ = ["ROTOR_LOAD_KEYS", "NodeLayout", "add_rotor_loads", "bow_nodal_moments",
           "described_rotor_loads", "moment_generalized_forces", "node_rotor_excitations",
           "rotor_force_vector", "rotor_load_function"]

#: the description tables of the rotor excitations
ROTOR_LOAD_KEYS = ("unbalance", "misalignment", "bow")


def described_rotor_loads(gb) -> bool:
    """Whether the description has ``[[unbalance]]``, ``[[misalignment]]`` or ``[[bow]]``."""
    return any(getattr(gb, k, ()) for k in ROTOR_LOAD_KEYS)


def rotor_load_function(F: np.ndarray, frequencies_hz: np.ndarray, moments=None):
    """Python ``forceUserFunction(mbs, t, itemNumber, q, q_t)`` of the rotor loads.

    Parameters
    ----------
    F : complex ndarray, shape (m, o)
        Per excitation ``F_hat`` over the element's ``o`` coordinates (N, N m).
    frequencies_hz : ndarray, shape (m,)
    moments : tuple, optional
        ``(kind, starts, reference)`` of nodes whose rotation coordinates hold global
        moments (beam and ANCF shafts): ``kind`` ``"beam"`` or ``"ancf"``, ``starts`` (k,)
        int the nodes' first coordinate in the element, ``reference`` (k, 9) the ANCF
        nodes' reference coordinates (:func:`moment_generalized_forces`).

    Returns
    -------
    callable
        Returns ``Re(exp(2 pi i f t) @ F)`` (ndarray, (o,)), the applied force.
    """
    F = np.asarray(F, complex)
    w = 2.0 * np.pi * np.asarray(frequencies_hz, float)
    if moments is None:
        def rotor_force(mbs, t, itemNumber, q, q_t):
            return (np.exp(1j * w * t) @ F).real
        return rotor_force
    kind, starts, reference = moments

    def rotor_force_moments(mbs, t, itemNumber, q, q_t):
        f = (np.exp(1j * w * t) @ F).real
        return moment_generalized_forces(kind, f, np.asarray(q), starts, reference)

    return rotor_force_moments


def moment_generalized_forces(kind: str, f: np.ndarray, q: np.ndarray, starts: np.ndarray,
                              reference: np.ndarray | None = None) -> np.ndarray:
    """The generalized forces of global moments on rotating beam or ANCF nodes.

    Parameters
    ----------
    kind : {"beam", "ancf"}
    f : ndarray, shape (o,)
        Forces with, at each node of ``starts``, the point map's small-rotation rows of a
        global moment ``(0, M_y, M_z)`` (N m): beam coordinates 4, 5 = ``M_y, M_z``; ANCF
        coordinates 6, 3 = ``M_y, -M_z``.
    q : ndarray, shape (o,)
        The element's coordinates (without reference values).
    starts : int ndarray, shape (k,)
        The nodes' first coordinate in ``f`` and ``q``.
    reference : ndarray, shape (k, 9), optional
        ANCF: the nodes' reference coordinates (slopes ``e_y``, ``e_z``).

    Returns
    -------
    ndarray, shape (o,)
        ``f`` with those rows replaced by the moment's virtual work per coordinate at ``q``.
    """
    f = np.array(f, float)
    b = starts
    if kind == "beam":
        my, mz = f[b + 4], f[b + 5]
        p0, p1 = q[b + 3], q[b + 4]
        c0, s0 = np.cos(p0), np.sin(p0)
        f[b + 4] = c0 * my + s0 * mz  # (Rx(psi_0) e_y) . M
        f[b + 5] = np.cos(p1) * (c0 * mz - s0 * my)  # (Rx(psi_0) Ry(psi_1) e_z) . M
        return f
    M = np.zeros((len(b), 3))
    M[:, 1], M[:, 2] = f[b + 6], -f[b + 3]
    ry = reference[:, 3:6] + q[b[:, None] + np.arange(3, 6)]
    rz = reference[:, 6:9] + q[b[:, None] + np.arange(6, 9)]
    f[b[:, None] + np.arange(3, 6)] = np.cross(M, ry)
    f[b[:, None] + np.arange(6, 9)] = np.cross(M, rz)
    return f


def _zero_jacobian(o: int):
    Z = np.zeros((o, o))

    def jacobian(mbs, t, itemNumber, q, q_t, fODE2, fODE2_t):
        return Z

    return jacobian


class NodeLayout:
    """The rows of :func:`models.core.rotor_loads.rotor_excitations` over the coordinates
    of discretized (beam, ANCF) shafts' nodes.

    Index ``offset[node] + c`` is coordinate ``c`` of a shaft node; the shafts' nodes in
    the description's shaft order.  ``station_row`` / ``rotation_row`` share a station
    between the two nodes around it linearly (the elements' interpolation).

    Parameters
    ----------
    h : ExudynGearbox
        Handle with ``info["beams"]`` (:class:`models.exudyn.shafts.BeamShaft` per shaft),
        ``info["point_map"]`` (:class:`models.exudyn.point_maps.NodePointMap`) and
        ``info["node_size"]``.
    """

    def __init__(self, h):
        self.beams = h.info["beams"]
        self.coordinates = h.info["point_map"].coordinates
        self.nodes, self.offset = [], {}
        n = 0
        for s in h.gearbox.shafts:
            for node in self.beams[s.name].nodes:
                self.nodes.append(node)
                self.offset[node] = n
                n += h.info["node_size"][node]
        self.n = n

    def _shares(self, shaft: str, station: float) -> list[tuple[int, float]]:
        """(node, weight) of the nodes around ``station`` (m), linear interpolation."""
        b = self.beams[shaft]
        x = np.asarray(b.x, float)
        tol = 1e-9 * max(1.0, float(x[-1]))
        if not x[0] - tol <= station <= x[-1] + tol:
            raise ValueError(f"shaft {shaft!r}: station {station} m outside [0, {x[-1]}] m")
        i = int(np.argmin(np.abs(x - station)))
        if abs(x[i] - station) <= tol:
            return [(b.nodes[i], 1.0)]
        j = int(np.searchsorted(x, station)) - 1
        xi = (station - x[j]) / (x[j + 1] - x[j])
        return [(b.nodes[j], 1.0 - xi), (b.nodes[j + 1], xi)]

    def point_row(self, shaft: str, station: float, coordinate: str) -> np.ndarray:
        """(n,) row of a point coordinate (``y``, ``z``, ``ry``, ``rz``) at a station."""
        c, w = self.coordinates[coordinate]
        r = np.zeros(self.n)
        for node, a in self._shares(shaft, station):
            r[self.offset[node] + c] += a * w
        return r

    def station_row(self, shaft: str, station: float, plane: str, d: int = 0) -> np.ndarray:
        """(n,) row of the translation in ``plane`` (``d = 0`` only)."""
        if d != 0:
            raise ValueError(f"d = {d}: node layouts have translations only (d = 0)")
        return self.point_row(shaft, station, plane)

    def rotation_row(self, shaft: str, station: float, plane: str) -> np.ndarray:
        """(n,) row of the section rotation in ``plane``: ``rz`` for ``y``, ``-ry`` for
        ``z`` (as :meth:`models.core.ritz.RitzLayout.rotation_row`)."""
        if plane == "y":
            return self.point_row(shaft, station, "rz")
        return -self.point_row(shaft, station, "ry")


def bow_nodal_moments(x: np.ndarray, length: float, bending_stiffness: float) -> np.ndarray:
    """Nodal moments (N m per m of bow) of a bow ``sin(pi x / L)`` on a linear element chain.

    Parameters
    ----------
    x : ndarray, shape (n_nodes,)
        Increasing node positions (m) along the shaft.
    length : float
        Shaft length ``L`` (m).
    bending_stiffness : float
        ``E I`` (N m^2).

    Returns
    -------
    ndarray, shape (n_nodes,)
        The generalized force on each node's section rotation in the bow's plane (module
        docstring): ``sum_e EI kappa_b,e (+1 at its second node, -1 at its first)``,
        ``kappa_b,e`` the mean curvature of the bow over element ``e``.
    """
    x = np.asarray(x, float)
    slope = (math.pi / length) * np.cos(math.pi * x / length)
    m = bending_stiffness * np.diff(slope) / np.diff(x)
    out = np.zeros(len(x))
    out[1:] += m
    out[:-1] -= m
    return out


def _rotating(ry: np.ndarray, rz: np.ndarray, amp: float, phase_deg: float, s: int):
    """``F_hat`` of a force turning in the sense ``s`` (as models.core.rotor_loads)."""
    return amp * np.exp(1j * s * math.radians(phase_deg)) * (ry - 1j * s * rz)


def node_rotor_excitations(gb: Gearbox, layout: NodeLayout,
                           speed_rpm: float) -> list[RotorExcitation]:
    """The rotor excitations of ``gb`` on a :class:`NodeLayout` (beam, ANCF shafts).

    Unbalance and misalignment as :func:`models.core.rotor_loads.rotor_excitations` on the
    layout's rows; each bow as its nodal moments (:func:`bow_nodal_moments`) turning with
    its shaft at order 1 (``magnitude``: the moments' norm, N m).

    Returns
    -------
    list of models.core.rotor_loads.RotorExcitation
        In the order unbalance, misalignment, bow (``force`` over ``layout.n``).
    """
    out = rotor_excitations(dataclasses.replace(gb, bow=()), layout, speed_rpm)
    spin = shaft_spin_rates(gb)
    for i, bw in enumerate(getattr(gb, "bow", ())):
        sh = gb.shaft(bw.shaft)
        beam = layout.beams[sh.name]
        m = bow_nodal_moments(beam.x, sh.length, sh.youngs_modulus * sh.second_moment)
        ry, rz = np.zeros(layout.n), np.zeros(layout.n)
        for xk, mk in zip(beam.x, m, strict=True):
            ry += mk * layout.rotation_row(sh.name, float(xk), "y")
            rz += mk * layout.rotation_row(sh.name, float(xk), "z")
        om = spin[sh.name] * motor_spin(speed_rpm)
        s = 1 if om >= 0 else -1
        out.append(RotorExcitation(
            "bow", i, sh.name, 1, abs(om) / (2 * math.pi),
            _rotating(ry, rz, bw.amplitude, bw.phase_deg, s), s,
            bw.amplitude * float(np.linalg.norm(m))))
    return out


def _node_coordinate(h, name: str) -> tuple[int, int]:
    """(node, coordinate) of an AMM DOF name on the modal Exudyn model."""
    if name in h.dofs:
        return tuple(h.dofs[name][:2])
    shaft, plane, k = name.split(".")
    nf = h.info["bases"][shaft].n_functions
    return h.info["shaft_modal_nodes"][shaft], int(k) + (nf if plane == "z" else 0)


def _modal_element(h):
    """Excitations, element nodes and ``F`` (m, o) on the modal model."""
    layout = ritz_layout(h.gearbox, h.info["bases"])
    exc = rotor_excitations(h.gearbox, layout, h.speed_rpm)
    F = np.stack([np.asarray(e.force, complex) for e in exc])  # (m, n_layout)
    used = np.flatnonzero(np.any(F != 0, axis=0))
    nodes, offsets, cols = [], {}, []
    for j in used:
        node, c = _node_coordinate(h, layout.dof_names[j])
        if node not in offsets:
            offsets[node] = sum(h.info["node_size"].get(n, 1) for n in nodes)
            nodes.append(node)
        cols.append(offsets[node] + c)
    o = sum(h.info["node_size"].get(n, 1) for n in nodes)
    Fo = np.zeros((len(exc), o), complex)
    Fo[:, cols] = F[:, used]
    return exc, nodes, Fo, None


def _node_element(h):
    """Excitations, element nodes, ``F`` (m, o) and the moment nodes on beam / ANCF."""
    layout = NodeLayout(h)
    exc = node_rotor_excitations(h.gearbox, layout, h.speed_rpm)
    F = np.stack([np.asarray(e.force, complex) for e in exc])  # (m, layout.n)
    size = h.info["node_size"]
    rot = [layout.coordinates[c][0] for c in ("ry", "rz")]
    nodes, starts, cols, moment = [], [], [], []
    o = 0
    for node in layout.nodes:
        k0 = layout.offset[node]
        block = F[:, k0:k0 + size[node]]
        if not np.any(block != 0):
            continue
        nodes.append(node)
        starts.append(o)
        cols.extend(range(k0, k0 + size[node]))
        if np.any(block[:, rot] != 0):
            moment.append(len(nodes) - 1)
        o += size[node]
    Fo = F[:, cols]
    moments = None
    if moment:
        b = np.array([starts[i] for i in moment], int)
        ref = np.array([h.info["node_reference"][nodes[i]] for i in moment], float)
        moments = ("ancf" if h.model == "ancf" else "beam", b, ref)
    return exc, nodes, Fo, moments


def add_rotor_loads(mbs, eii, h) -> list[dict]:
    """Add the description's rotor excitations to an Exudyn model being built.

    Parameters
    ----------
    mbs : exudyn.MainSystem
    eii : module
        ``exudyn.itemInterface``.
    h : ExudynGearbox
        Handle after its structure is built (modal: ``info["bases"]``,
        ``info["shaft_modal_nodes"]``, ``dofs``; beam / ANCF: ``info["beams"]``,
        ``info["point_map"]``, ``info["node_reference"]``); ``info["rotor_loads"]`` is set to
        one dict per excitation (``kind``, ``index``, ``shaft``, ``order``,
        ``frequency_hz``, ``magnitude`` N or N m), ``info["rotor_load_object"]`` to the
        element's object number and ``info["rotor_load_element"]`` to its (nodes, force
        function) (:func:`rotor_force_vector`).

    Returns
    -------
    list of dict
        ``info["rotor_loads"]`` (empty, and nothing added, without rotor excitations).
    """
    if not described_rotor_loads(h.gearbox):
        return []
    exc, nodes, Fo, moments = (_modal_element if h.model == "modal" else _node_element)(h)
    o = Fo.shape[1]
    freqs = np.array([e.frequency_hz for e in exc])
    force = rotor_load_function(Fo, freqs, moments)
    obj = mbs.AddObject(eii.ObjectGenericODE2(
        nodeNumbers=nodes, massMatrix=np.zeros((o, o)), forceUserFunction=force,
        jacobianUserFunction=_zero_jacobian(o)))
    h.info["rotor_load_object"] = obj
    h.info["rotor_load_element"] = (nodes, force)
    h.info["rotor_loads"] = [
        {"kind": e.kind, "index": e.index, "shaft": e.shaft, "order": e.order,
         "frequency_hz": float(e.frequency_hz), "magnitude": float(e.magnitude)} for e in exc]
    return h.info["rotor_loads"]


def rotor_force_vector(h, t: float, q=None) -> np.ndarray:
    """The rotor loads' generalized force (n_ode2,) at time ``t`` (s) on an assembled model.

    Parameters
    ----------
    h : ExudynGearbox
        Built with rotor excitations (:func:`add_rotor_loads`) and assembled.
    t : float
    q : array_like, shape (n_ode2,), optional
        Coordinates (the moments' rotation on beam / ANCF nodes); default the system's
        current ones.

    Returns
    -------
    ndarray, shape (n_ode2,)
        N, N m; zero without rotor excitations.
    """
    n = int(h.mbs.systemData.ODE2Size())
    out = np.zeros(n)
    if "rotor_load_element" not in h.info:
        return out
    q = np.asarray(h.mbs.systemData.GetODE2Coordinates() if q is None else q, float)
    nodes, force = h.info["rotor_load_element"]
    idx = np.concatenate([h.coordinate(nd, 0) + np.arange(h.info["node_size"].get(nd, 1))
                          for nd in nodes])
    out[idx] = force(h.mbs, float(t), h.info["rotor_load_object"], q[idx], np.zeros(len(idx)))
    return out

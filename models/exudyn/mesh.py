"""Gear-mesh force user functions for Exudyn ``ObjectGenericODE2`` mesh elements.

A mesh element is an ``ObjectGenericODE2`` (zero mass matrix) over the nodes whose coordinates
the mesh deflection uses.  With ``w`` the weight vector over those coordinates (from
:mod:`models.gears.geometry`: ``u = rb_A theta_A - rb_B theta_B + l . (d_A - d_B)``) the generalized
force is ``-w F`` with the mesh force (Eq. 12)

    F = k(p(t)) f(u + e(p(t))) + c f'(u + e) u',   f from Eqs. 10-11 (half backlash u_c,
                                                    ratio lambda),

the mesh phase ``p(t)`` in cycles (``order * motor angle / 2 pi``) and ``e`` the faults'
unloaded transmission error (runout, pitch errors; 0 when healthy, see
:mod:`models.gears.transmission_error`).

Two implementations, each with an analytic ``jacobianUserFunction``
(``w w^T (fODE2 dF/du + fODE2_t dF/du')``, exact on each backlash branch):

* :func:`python_mesh_function` / :func:`python_meshes_function` -- a Python
  ``forceUserFunction`` for one mesh or for all meshes in one element (any stiffness
  model, any speed profile);
* :func:`symbolic_mesh_function` -- a C++ function recorded with ``exudyn.symbolic``.  In
  Exudyn 1.13.6 a symbolic vector argument may have at most 7 entries (see
  :mod:`models.exudyn.esym_repro`), so the symbolic element acts on a small auxiliary
  node holding the mesh deflections ``u_i = w_i . q`` (one per mesh, at most 7), each tied
  to the structure by one linear ``CoordinateVectorConstraint`` on a
  ``MarkerObjectODE2Coordinates`` (:func:`add_symbolic_meshes`, used by the builder), or
  partial deflections ``u_j = w_j . q_j`` per node (:func:`add_symbolic_mesh`).  Supported
  there: constant and sinusoidal stiffness at constant speed (the phase is then
  ``f_mesh t``), backlash, damping; no faults (the builder refuses them).
"""

from __future__ import annotations

import math

import numpy as np

from models.gears.mesh_stiffness import scalar_function

__all__ = [
    "python_mesh_function",
    "python_meshes_function",
    "python_mesh_jacobian",
    "python_meshes_jacobian",
    "deflection_jacobian",
    "symbolic_mesh_function",
    "add_symbolic_mesh",
    "add_symbolic_meshes",
    "MeshLaw",
]


class MeshLaw:
    """Mesh force law of one mesh: stiffness model at the phase, damping, backlash.

    Parameters
    ----------
    stiffness : object with ``value(p)`` and ``mean``
        Stiffness model (N/m) of :mod:`models.gears.mesh_stiffness` at phase p in cycles.
    phase : callable
        ``phase(t)`` -> mesh phase in cycles at time t (s).
    damping : float
        Mesh damping c (N s/m).
    half_backlash : float
        u_c (m), >= 0.
    stiffness_ratio : float
        lambda in [0, 1].
    linear : bool
        Ignore backlash (in-contact linear model).
    constant : bool
        Use the mean stiffness (no variation).
    transmission_error : object with ``value(p)`` and ``scalar()``, optional
        Unloaded transmission error (m) at the mesh phase
        (:class:`models.gears.transmission_error.MeshTransmissionError`); the force acts on
        ``u + e``.  None: no transmission error.
    """

    def __init__(self, stiffness, phase, damping=0.0, half_backlash=0.0, stiffness_ratio=0.0,
                 linear=False, constant=False, transmission_error=None):
        self.stiffness = stiffness
        self.phase = phase
        self.c = float(damping)
        self.uc = float(half_backlash)
        self.lam = float(stiffness_ratio)
        self.linear = bool(linear) or self.uc == 0.0
        self.constant = bool(constant)
        self.k_mean = float(stiffness.mean)
        self._k_of_phase = scalar_function(stiffness)
        self.transmission_error = transmission_error
        self._e_of_phase = (None if transmission_error is None
                            else transmission_error.scalar())

    def e(self, t: float) -> float:
        """Unloaded transmission error (m) at time t (0 without one)."""
        if self._e_of_phase is None:
            return 0.0
        return self._e_of_phase(self.phase(t))

    def k(self, t: float) -> float:
        """Mesh stiffness (N/m) at time t."""
        if self.constant:
            return self.k_mean
        return self._k_of_phase(self.phase(t))

    def force(self, t: float, u: float, ud: float) -> float:
        """Mesh force F (N), compression positive; ``u`` is the bodies' deflection (m)."""
        if self._e_of_phase is None:
            k = self.k(t)
        else:  # one phase evaluation for k and e (called every step by the user functions)
            p = self.phase(t)
            k = self.k_mean if self.constant else self._k_of_phase(p)
            u = u + self._e_of_phase(p)
        if self.linear:
            return k * u + self.c * ud
        uc, lam = self.uc, self.lam
        if u > uc:
            return k * (u - (1.0 - lam) * uc) + self.c * ud
        if u < -uc:
            return k * (u + (1.0 - lam) * uc) + self.c * ud
        return lam * (k * u + self.c * ud)

    def derivatives(self, t: float, u: float, ud: float) -> tuple[float, float]:
        """Partial derivatives of :meth:`force`: (dF/du in N/m, dF/du' in N s/m).

        Exact on each backlash branch (the law is piecewise linear in u and u'); at a
        branch boundary the branch that :meth:`force` uses is taken.
        """
        if self._e_of_phase is None or self.linear:
            k = self.k(t)
        else:  # one phase evaluation for k and e, as in force()
            p = self.phase(t)
            k = self.k_mean if self.constant else self._k_of_phase(p)
            u = u + self._e_of_phase(p)
        if self.linear or u > self.uc or u < -self.uc:
            return k, self.c
        return self.lam * k, self.lam * self.c


def python_mesh_function(weights, law: MeshLaw):
    """Python ``forceUserFunction(mbs, t, itemNumber, q, q_t)`` of a mesh GenericODE2.

    Parameters
    ----------
    weights : array_like, shape (n_coordinates,)
        ``u = weights . q`` (m) over all coordinates of the element's nodes.
    law : MeshLaw

    Returns
    -------
    callable
        Returns the generalized force ``-weights * F`` (list, length n_coordinates).
    """
    w = np.asarray(weights, float)
    minus_w = -w
    force = law.force

    # q, q_t arrive as numpy arrays: two dot products and one scaled copy, no temporaries
    # beyond the returned array (measured ~3x cheaper than indexing the nonzeros)
    def mesh_force(mbs, t, itemNumber, q, q_t):
        return minus_w * force(t, float(w @ q), float(w @ q_t))

    return mesh_force


def python_meshes_function(weights, laws):
    """Python ``forceUserFunction`` of one GenericODE2 carrying several meshes.

    Parameters
    ----------
    weights : array_like, shape (n_mesh, n_coordinates)
        Row i: ``u_i = weights[i] . q`` (m) over all coordinates of the element's nodes.
    laws : sequence of MeshLaw
        One per row.

    Returns
    -------
    callable
        Returns the generalized force ``-weights^T F`` (ndarray, n_coordinates).
    """
    W = np.asarray(weights, float)
    minus_wt = -W.T.copy()
    forces = [law.force for law in laws]
    if len(forces) == 1:
        return python_mesh_function(W[0], laws[0])

    def meshes_force(mbs, t, itemNumber, q, q_t):
        u = W @ q
        ud = W @ q_t
        return minus_wt @ [f(t, float(a), float(b)) for f, a, b in zip(forces, u, ud, strict=True)]

    return meshes_force


def python_mesh_jacobian(weights, law: MeshLaw):
    """Analytic ``jacobianUserFunction`` of the mesh element of :func:`python_mesh_function`.

    Exudyn's signature ``(mbs, t, itemNumber, q, q_t, fODE2, fODE2_t)``; it returns the
    derivative of the element's left-hand side ``+w F`` (the user force ``-w F`` is on the
    right-hand side), ``w w^T (fODE2 dF/du + fODE2_t dF/du')``, dense
    (n_coordinates, n_coordinates).
    """
    return python_meshes_jacobian(np.asarray(weights, float)[None, :], [law])


def python_meshes_jacobian(weights, laws):
    """Analytic ``jacobianUserFunction`` of the element of :func:`python_meshes_function`.

    Parameters
    ----------
    weights : array_like, shape (n_mesh, n_coordinates)
    laws : sequence of MeshLaw

    Returns
    -------
    callable
        ``(mbs, t, itemNumber, q, q_t, fODE2, fODE2_t)`` ->
        ``W^T diag(fODE2 dF_i/du_i + fODE2_t dF_i/du_i') W``, ndarray
        (n_coordinates, n_coordinates): the derivative of the left-hand side ``+W^T F``.
    """
    W = np.asarray(weights, float)
    wt = W.T.copy()
    derivs = [law.derivatives for law in laws]

    def meshes_jacobian(mbs, t, itemNumber, q, q_t, fODE2, fODE2_t):
        g = []
        for d, a, b in zip(derivs, W @ q, W @ q_t, strict=True):
            ku, cu = d(t, float(a), float(b))
            g.append(fODE2 * ku + fODE2_t * cu)
        return (wt * g) @ W

    return meshes_jacobian


def deflection_jacobian(laws):
    """Analytic ``jacobianUserFunction`` of the symbolic element on the auxiliary node.

    The auxiliary coordinates are the mesh deflections themselves and the element returns
    ``[-F_1, ..., -F_m]``, so its left-hand-side derivative is
    ``diag(fODE2 dF_i/du_i + fODE2_t dF_i/du_i')``.  A Python function: Exudyn 1.13.6 cannot
    record a symbolic function that returns a matrix (``SetUserFunctionFromDict`` with
    ``returnType`` ``"NumpyMatrix"`` raises "Matrix returnType not implemented"); it is
    called only when the Newton Jacobian is updated, not per iteration.
    """
    derivs = [law.derivatives for law in laws]

    def aux_jacobian(mbs, t, itemNumber, q, q_t, fODE2, fODE2_t):
        g = []
        for d, a, b in zip(derivs, q, q_t, strict=True):
            ku, cu = d(t, float(a), float(b))
            g.append(fODE2 * ku + fODE2_t * cu)
        return np.diag(g)

    return aux_jacobian


def symbolic_mesh_function(mbs, item, law: MeshLaw, mesh_frequency_hz: float,
                           variation: float = 0.0, n_parts: int = 2):
    """Record a C++ (``exudyn.symbolic``) force function of the 2-coordinate auxiliary node.

    The element's ``n_parts`` coordinates are partial deflections ``u_j`` with
    ``u = sum_j u_j``; the returned force is ``-F`` on each.  Stiffness
    ``k_mean (1 + variation cos(2 pi f_mesh t))``.

    Parameters
    ----------
    mbs : exudyn.MainSystem
    item : ObjectIndex
        The mesh ``ObjectGenericODE2`` (on the auxiliary node).
    law : MeshLaw
    mesh_frequency_hz : float
    variation : float
        Relative stiffness variation (0 for constant).

    Returns
    -------
    exudyn.symbolic.UserFunction
        Keep it alive as long as the system (the builder stores it in ``mbs.variables``).
    """
    import exudyn as exu

    esym = exu.symbolic
    esym.SetRecording(True)
    try:
        t = esym.Real("t", 0.0)
        item_number = esym.Real("itemNumber", 0)
        q = esym.Vector("q", [0.0] * n_parts)
        q_t = esym.Vector("q_t", [0.0] * n_parts)
        u = q[0]
        ud = q_t[0]
        for j in range(1, n_parts):
            u = u + q[j]
            ud = ud + q_t[j]
        k = esym.Real(law.k_mean)
        if not law.constant and variation != 0.0:
            k = law.k_mean * (1.0 + variation * esym.cos(2.0 * math.pi * mesh_frequency_hz * t))
        c = esym.Real(law.c)
        if law.linear:
            F = k * u + c * ud
        else:
            uc, lam = esym.Real(law.uc), esym.Real(law.lam)
            one = esym.Real(1.0)
            f_pos = k * (u - (one - lam) * uc) + c * ud
            f_neg = k * (u + (one - lam) * uc) + c * ud
            f_in = lam * (k * u + c * ud)
            F = esym.IfThenElse(u > uc, f_pos, esym.IfThenElse(u < -uc, f_neg, f_in))
        ret = esym.Vector([-F] * n_parts)
    finally:
        esym.SetRecording(False)
    fn = {"functionName": "meshForce", "argList": [mbs, t, item_number, q, q_t],
          "argTypeList": ["MainSystem", "Real", "Index", "StdVector", "StdVector"],
          "returnValue": ret, "returnType": "StdVector"}
    uf = esym.UserFunction()
    uf.SetUserFunctionFromDict(mbs, fn, "forceUserFunction", item, "None")
    # the expression tree must live as long as the function: keep these too
    keep = mbs.variables.setdefault("_symbolic_keep_alive", [])
    keep.append((t, item_number, q, q_t, ret, fn, uf))
    return uf


def add_symbolic_mesh(mbs, parts, law: MeshLaw, mesh_frequency_hz: float,
                      variation: float = 0.0):
    """Mesh element with a C++ force function on an auxiliary node of partial deflections.

    For parts ``(node_j, w_j, ref_j)`` the auxiliary ``NodeGenericODE2`` holds
    ``u_j = w_j . q_j`` (at most 7 parts), each tied to its node by a linear
    ``CoordinateVectorConstraint`` with marker 0 on the node and marker 1 on the auxiliary
    node: Exudyn's equation is ``X_1 q_m1 - X_0 q_m0 - offset = 0`` (marker 1 minus marker
    0) and ``MarkerNodeCoordinates`` vectors include the reference coordinates ``ref_j``, so
    ``X_0 = w_j``, ``X_1 = e_j`` and ``offset = -w_j . ref_j``.  Initial values of the
    auxiliary coordinates must satisfy the constraints (``u_j = w_j . q_j(0)``; see
    :func:`models.exudyn.build.static_initial_state`), otherwise the index-3 solver
    starts with a jump that excites a transient.  The symbolic
    ``ObjectGenericODE2`` on the auxiliary node returns ``-F [1, ..., 1]`` with
    ``u = sum_j u_j``; the Lagrange multipliers carry ``-F w_j`` onto the node coordinates.

    Parameters
    ----------
    parts : sequence of (NodeIndex, array_like, array_like or None)
        Node, weights over all its coordinates, its reference coordinates (None: zeros).
    law : MeshLaw
    mesh_frequency_hz, variation : float
        See :func:`symbolic_mesh_function`.

    Returns
    -------
    dict
        ``node``, ``object``, ``constraints``, ``function``, ``weights``.
    """
    import exudyn.itemInterface as eii  # noqa: N813

    n = len(parts)
    if not 1 <= n <= 7:
        raise ValueError(f"symbolic mesh: 1..7 parts supported, got {n}")
    aux = mbs.AddNode(eii.NodeGenericODE2(referenceCoordinates=[0.0] * n,
                                          initialCoordinates=[0.0] * n,
                                          initialCoordinates_t=[0.0] * n,
                                          numberOfODE2Coordinates=n))
    m_aux = mbs.AddMarker(eii.MarkerNodeCoordinates(nodeNumber=aux))
    cons = []
    for j, (node, w, ref) in enumerate(parts):
        w = np.asarray(w, float)
        ref = np.zeros_like(w) if ref is None else np.asarray(ref, float)
        m = mbs.AddMarker(eii.MarkerNodeCoordinates(nodeNumber=node))
        sel = np.zeros((1, n))
        sel[0, j] = 1.0
        # c = X1 q_m1 - X0 q_m0 - offset = 0 (marker 1 minus marker 0), and the
        # MarkerNodeCoordinates vectors include the reference values: u_j = w . q_j
        cons.append(mbs.AddObject(eii.CoordinateVectorConstraint(
            markerNumbers=[m, m_aux], scalingMarker0=w.reshape(1, -1), scalingMarker1=sel,
            offset=[-float(w @ ref)])))
    obj = mbs.AddObject(eii.ObjectGenericODE2(nodeNumbers=[aux], massMatrix=np.zeros((n, n))))
    uf = symbolic_mesh_function(mbs, obj, law, mesh_frequency_hz, variation, n)
    mbs.SetObjectParameter(obj, "forceUserFunction", uf)
    return {"node": aux, "object": obj, "constraints": cons, "function": uf,
            "weights": [np.asarray(p[1], float) for p in parts],
            "parts": [p[0] for p in parts]}


def _symbolic_force(esym, law: MeshLaw, u, ud, t, mesh_frequency_hz: float, variation: float):
    """Recorded expression of the mesh force F(t, u, u') (Eqs. 10-12)."""
    k = esym.Real(law.k_mean)
    if not law.constant and variation != 0.0:
        k = law.k_mean * (1.0 + variation * esym.cos(2.0 * math.pi * mesh_frequency_hz * t))
    c = esym.Real(law.c)
    if law.linear:
        return k * u + c * ud
    uc, lam = esym.Real(law.uc), esym.Real(law.lam)
    one = esym.Real(1.0)
    f_pos = k * (u - (one - lam) * uc) + c * ud
    f_neg = k * (u + (one - lam) * uc) + c * ud
    f_in = lam * (k * u + c * ud)
    return esym.IfThenElse(u > uc, f_pos, esym.IfThenElse(u < -uc, f_neg, f_in))


def add_symbolic_meshes(mbs, meshes, laws, mesh_frequencies_hz, variations,
                        analytic_jacobian: bool = True):
    """All meshes as one C++ force function on an auxiliary node of mesh deflections.

    Mesh i spans nodes with weights ``w_i`` (its deflection ``u_i = w_i . q``).  A
    zero-matrix ``ObjectGenericODE2`` over those nodes gives a
    ``MarkerObjectODE2Coordinates`` (its vector includes the reference coordinates, like
    ``MarkerNodeCoordinates``), and one ``CoordinateVectorConstraint`` per mesh ties
    coordinate i of the auxiliary node to ``u_i``: marker 0 on the span, marker 1 on the
    auxiliary node, ``X_0 = w_i``, ``X_1 = e_i``, ``offset = -w_i . ref_i``.  One symbolic
    ``ObjectGenericODE2`` on the auxiliary node returns ``[-F_1, ..., -F_m]``.  Compared with
    :func:`add_symbolic_mesh` per mesh (one partial deflection per node): one algebraic
    equation per mesh instead of one per node, and one function call for all meshes.

    Parameters
    ----------
    meshes : sequence of (list of NodeIndex, array_like, array_like)
        Per mesh: its nodes, weights over their stacked coordinates (n_c,) and the stacked
        reference coordinates (n_c,).  At most 7 meshes (one symbolic vector entry each).
    laws : sequence of MeshLaw
    mesh_frequencies_hz, variations : sequence of float
        Per mesh, see :func:`symbolic_mesh_function`.
    analytic_jacobian : bool
        Give the element the analytic Jacobian of :func:`deflection_jacobian` (otherwise
        Exudyn differentiates the C++ function numerically).

    Returns
    -------
    dict
        ``node`` (auxiliary), ``object`` (symbolic element), ``spans``, ``constraints``,
        ``function``.
    """
    import exudyn as exu
    import exudyn.itemInterface as eii  # noqa: N813

    n = len(meshes)
    if not 1 <= n <= 7:
        raise ValueError(f"symbolic meshes: 1..7 meshes per function supported, got {n}")
    aux = mbs.AddNode(eii.NodeGenericODE2(referenceCoordinates=[0.0] * n,
                                          initialCoordinates=[0.0] * n,
                                          initialCoordinates_t=[0.0] * n,
                                          numberOfODE2Coordinates=n))
    m_aux = mbs.AddMarker(eii.MarkerNodeCoordinates(nodeNumber=aux))
    spans, cons = [], []
    for i, (nodes, w, ref) in enumerate(meshes):
        w = np.asarray(w, float)
        ref = np.zeros_like(w) if ref is None else np.asarray(ref, float)
        span = mbs.AddObject(eii.ObjectGenericODE2(nodeNumbers=list(nodes),
                                                   massMatrix=np.zeros((w.size, w.size))))
        m = mbs.AddMarker(eii.MarkerObjectODE2Coordinates(objectNumber=span))
        sel = np.zeros((1, n))
        sel[0, i] = 1.0
        cons.append(mbs.AddObject(eii.CoordinateVectorConstraint(
            markerNumbers=[m, m_aux], scalingMarker0=w.reshape(1, -1), scalingMarker1=sel,
            offset=[-float(w @ ref)])))
        spans.append(span)
    obj = mbs.AddObject(eii.ObjectGenericODE2(nodeNumbers=[aux], massMatrix=np.zeros((n, n))))
    esym = exu.symbolic
    esym.SetRecording(True)
    try:
        t = esym.Real("t", 0.0)
        item_number = esym.Real("itemNumber", 0)
        q = esym.Vector("q", [0.0] * n)
        q_t = esym.Vector("q_t", [0.0] * n)
        ret = esym.Vector([-_symbolic_force(esym, law, q[i], q_t[i], t, f, v)
                           for i, (law, f, v) in enumerate(zip(laws, mesh_frequencies_hz,
                                                                variations, strict=True))])
    finally:
        esym.SetRecording(False)
    fn = {"functionName": "meshForces", "argList": [mbs, t, item_number, q, q_t],
          "argTypeList": ["MainSystem", "Real", "Index", "StdVector", "StdVector"],
          "returnValue": ret, "returnType": "StdVector"}
    uf = esym.UserFunction()
    uf.SetUserFunctionFromDict(mbs, fn, "forceUserFunction", obj, "None")
    mbs.SetObjectParameter(obj, "forceUserFunction", uf)
    if analytic_jacobian:
        mbs.SetObjectParameter(obj, "jacobianUserFunction", deflection_jacobian(laws))
    keep = mbs.variables.setdefault("_symbolic_keep_alive", [])
    keep.append((t, item_number, q, q_t, ret, fn, uf))
    return {"node": aux, "object": obj, "spans": spans, "constraints": cons, "function": uf}

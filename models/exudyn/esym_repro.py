"""Minimal reproduction: ``exudyn.symbolic.Vector`` with a name and >= 8 entries (Exudyn 1.13.6).

Run in a subprocess (it may kill the interpreter)::

    python -m models.exudyn.esym_repro N [record]

* ``N`` entries, no argument: create ``esym.Vector('q', [0.] * N)`` and delete it.
  N <= 7: fine.  N >= 8: ``free(): invalid pointer`` / ``munmap_chunk(): invalid pointer``
  (abort, exit code 134) or silent heap corruption (N = 12, 13, 20 exit 0).
* ``record``: record a GenericODE2 ``forceUserFunction`` F = -w k (w . q) on N coordinates,
  set it with ``esym.UserFunction().SetUserFunctionFromDict`` and linearize.  N <= 7: K equals
  k w w^T.  N >= 8: the interpreter dies while indexing ``q[i]`` (segfault, exit 139), even
  when the vectors are never freed.

A named vector is what a symbolic user function's ``q``/``q_t`` arguments must be, so a
symbolic mesh function may see at most 7 coordinates: see :mod:`models.exudyn.mesh` for the
route used instead (auxiliary mesh coordinates).
"""

import sys

import numpy as np


def main(n: int, record: bool) -> None:
    import exudyn as exu
    import exudyn.itemInterface as eii  # noqa: N813

    esym = exu.symbolic
    if not record:
        q = esym.Vector("q", [0.0] * n)
        del q
        print("deleted", flush=True)
        return
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    nd = mbs.AddNode(eii.NodeGenericODE2(referenceCoordinates=[0.0] * n,
                                         initialCoordinates=[0.0] * n,
                                         initialCoordinates_t=[0.0] * n,
                                         numberOfODE2Coordinates=n))
    mbs.AddObject(eii.ObjectGenericODE2(nodeNumbers=[nd], massMatrix=np.eye(n)))
    o = mbs.AddObject(eii.ObjectGenericODE2(nodeNumbers=[nd], massMatrix=np.zeros((n, n))))
    w = np.linspace(1.0, 2.0, n)
    esym.SetRecording(True)
    t = esym.Real("t", 0.0)
    item = esym.Real("itemNumber", 0)
    q = esym.Vector("q", [0.0] * n)
    q_t = esym.Vector("q_t", [0.0] * n)
    print("vectors created", flush=True)
    u = esym.Real(0.0)
    for i in range(n):
        u = u + float(w[i]) * q[i]
    print("recorded u", flush=True)
    ret = esym.Vector([-1e4 * float(w[i]) * u for i in range(n)])
    esym.SetRecording(False)
    fn = {"functionName": "F", "argList": [mbs, t, item, q, q_t],
          "argTypeList": ["MainSystem", "Real", "Index", "StdVector", "StdVector"],
          "returnValue": ret, "returnType": "StdVector"}
    uf = esym.UserFunction()
    uf.SetUserFunctionFromDict(mbs, fn, "forceUserFunction", o, "None")
    mbs.SetObjectParameter(o, "forceUserFunction", uf)
    mbs.Assemble()
    K = np.asarray(mbs.ComputeLinearizedSystem()[1])
    print("K ok" if np.allclose(K, 1e4 * np.outer(w, w), rtol=1e-6) else "K wrong", flush=True)


if __name__ == "__main__":
    main(int(sys.argv[1]), "record" in sys.argv[2:])

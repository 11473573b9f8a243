"""Testbed gearbox with modal shafts built into an Exudyn system; natural frequencies."""

import exudyn as exu

from models.exudyn.build import build_exudyn_gearbox
from models.testbed import testbed


def main():
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    h = build_exudyn_gearbox(mbs, testbed(), shafts="modal", mesh_function="linear",
                             sensors=False)
    mbs.Assemble()
    f, _ = mbs.ComputeODE2Eigenvalues(constrainedCoordinates=h.constrained_coordinates(),
                                      convert2Frequencies=True, ignoreAlgebraicEquations=True)
    print("lowest frequencies (Hz):", [round(float(x), 1) for x in sorted(f)[:6]])
    return sorted(f)


if __name__ == "__main__":
    main()

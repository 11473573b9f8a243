"""Mean mesh stiffness of spur gears from ISO 6336-1:2019, method B (clause 9).

Single-pair stiffness c' = c'_th C_M C_R C_B cos(beta) with the theoretical value
c'_th = 1 / q' from the series of eq. (95) (external spur gears, x the profile shifts,
z_n the numbers of teeth), C_M = 0.8 (measured vs theoretical), C_R = 1 (solid gear
blanks) and the basic-rack factor C_B = [1 + 0.5 (1.2 - h_fP/m)] [1 - 0.02 (20 deg - alpha)]
with h_fP = 1.25 m.  The mesh stiffness is c_gamma_alpha = c' (0.75 eps_alpha + 0.25).
Units in the standard are N/(mm um); per face width b (mm) this gives N/um.
The load correction for F_t/b < 100 N/mm is not applied (stated in the result).
"""

from __future__ import annotations

__all__ = ["single_pair_stiffness", "mesh_stiffness_iso"]


def _q_prime(z1: int, z2: int, x1: float, x2: float) -> float:
    return (
        0.04723
        + 0.15551 / z1
        + 0.25791 / z2
        - 0.00635 * x1
        - 0.11654 * x1 / z1
        - 0.00193 * x2
        - 0.24188 * x2 / z2
        + 0.00529 * x1**2
        + 0.00182 * x2**2
    )


def single_pair_stiffness(z1, z2, x1=0.0, x2=0.0, pressure_angle_deg=20.0) -> float:
    """c' in N/(mm um) for solid spur gears."""
    c_th = 1.0 / _q_prime(z1, z2, x1, x2)
    c_b = (1 + 0.5 * (1.2 - 1.25)) * (1 - 0.02 * (20.0 - pressure_angle_deg))
    return c_th * 0.8 * 1.0 * c_b


def mesh_stiffness_iso(z1, z2, face_width, contact_ratio, x1=0.0, x2=0.0,
                       pressure_angle_deg=20.0) -> float:
    """Mean mesh stiffness c_gamma_alpha * b in N/m (face width in m)."""
    c1 = single_pair_stiffness(z1, z2, x1, x2, pressure_angle_deg)
    c_gamma = c1 * (0.75 * contact_ratio + 0.25)  # N/(mm um)
    return c_gamma * (face_width * 1e3) * 1e6  # N/um per mm of face -> N/m

"""Sizing physics: screw shaft checks, load torques and life; the axis physics is re-exported.

The plant-box physics (inertia, damping, interval arithmetic, the paper's Section
5.1) lives in :mod:`ballscrew_opt.axis`, one floor below, so that physical
problem files and sizing use one implementation; its names stay importable
from here.

Everything here accepts numpy arrays (broadcast) so that the ranking code can
call it for many candidates at once.
"""

from __future__ import annotations

import math

import numpy as np

from ballscrew_opt.axis import (  # noqa: F401  (re-exported: one implementation in axis.py)
    CRITICAL_SPEED_SAFETY,
    END_FIXITY,
    GRAVITY_M_S2,
    PAPER_PRINTED_BOX,
    STEEL_DENSITY_KG_M3,
    STEEL_YOUNG_MODULUS_PA,
    Interval,
    Section51Reproduction,
    axis_box,
    check_end_fixity,
    critical_speed_rpm,
    cylinder_inertia_kgm2,
    plant_box_from_physics,
    reflected_damping_nms_rad,
    reflected_mass_inertia_kgm2,
    reproduce_section_5_1,
)

#: Safety factor on the Euler buckling load (THK A15 eq 5, HIWIN/NSK: 0.5).
BUCKLING_SAFETY = 0.5
#: Axial load at which one nut of a double-nut preload unloads, in units of the
#: preload: 2^(3/2) ~ 2.83 (Hertz contact, the "2.8 F_a0" rule of THK and NSK).
PRELOAD_RELEASE_RATIO = 2.0**1.5
#: Coefficient of the preload drag torque T_d = 0.05 (tan lead angle)^-0.5 F_a0 l / 2pi
#: (THK A15, "Torque Due to a Preload on the Ball Screw").
PRELOAD_TORQUE_COEFFICIENT = 0.05

# --- torques -----------------------------------------------------------------------
def force_to_torque_nm(force_n, lead_m, efficiency=1.0):
    """Motor torque that drives an axial force through the screw, F l / (2 pi eta), N m."""
    lead = np.asarray(lead_m, dtype=float)
    return np.asarray(force_n, dtype=float) * lead / (2 * math.pi * np.asarray(efficiency))


def preload_torque_nm(preload_n, lead_m, nominal_diameter_m):
    """Drag torque of a preloaded nut, T_d = 0.05 (tan b)^-0.5 F_a0 l / 2 pi, N m.

    tan b = l / (pi d) is the lead angle (THK A15 "Torque Due to a Preload").
    """
    lead = np.asarray(lead_m, dtype=float)
    tan_lead_angle = lead / (math.pi * np.asarray(nominal_diameter_m, dtype=float))
    return PRELOAD_TORQUE_COEFFICIENT * tan_lead_angle**-0.5 * np.asarray(preload_n) * lead / (
        2 * math.pi
    )


# --- screw shaft checks ----------------------------------------------------------
def buckling_load_n(root_diameter_m, length_m, end_fixity: str, safety=BUCKLING_SAFETY):
    """Permissible compressive load from Euler buckling, N (THK A15 eq 5).

    P = safety * N pi^2 E I / L^2,  I = pi d_r^4 / 64.
    """
    n_factor = END_FIXITY[check_end_fixity(end_fixity)][1]
    d = np.asarray(root_diameter_m, dtype=float)
    inertia_m4 = math.pi * d**4 / 64.0
    return safety * n_factor * math.pi**2 * STEEL_YOUNG_MODULUS_PA * inertia_m4 / np.asarray(
        length_m, dtype=float
    ) ** 2


#: Permissible tensile/compressive stress of the screw shaft, Pa (THK A15 eq 6,
#: "Permissible Tensile Compressive Load": sigma = 147 MPa).
PERMISSIBLE_SHAFT_STRESS_PA = 147e6


def shaft_root_area_m2(root_diameter_m):
    """Cross-section of the screw shaft at its root (thread minor) diameter, A = pi d_r^2 / 4,
    m^2 (THK A15 eq 6; the area of the yield check and of the shaft's axial stiffness)."""
    return math.pi * np.asarray(root_diameter_m, dtype=float) ** 2 / 4.0


def permissible_tensile_load_n(root_diameter_m, stress_pa=PERMISSIBLE_SHAFT_STRESS_PA):
    """Permissible tensile/compressive axial load of the shaft, P = sigma A, N (THK A15 eq 6).

    A = pi d_r^2 / 4 (:func:`shaft_root_area_m2`); with sigma = 147 MPa this is THK's
    P = 116 d_r^2 (d_r in mm; 147 pi / 4 = 115.45, which THK rounds to 116).
    """
    return np.asarray(stress_pa, dtype=float) * shaft_root_area_m2(root_diameter_m)


def dn_value(diameter_m, speed_rpm):
    """DN = d [mm] * n [rpm] (THK A15 "DN Value"; d is the ball centre or nominal diameter)."""
    return np.asarray(diameter_m, dtype=float) * 1e3 * np.asarray(speed_rpm, dtype=float)


def l10_life_rev(dynamic_load_rating_n, mean_axial_load_n, load_factor_fw=1.0):
    """Rated life L10 = (C_a / (f_w F_m))^3 * 1e6 revolutions (THK A15 "Service Life")."""
    ratio = np.asarray(dynamic_load_rating_n, dtype=float) / (
        np.asarray(load_factor_fw, dtype=float) * np.asarray(mean_axial_load_n, dtype=float)
    )
    return ratio**3 * 1e6


def mean_axial_load_n(forces_n, revolutions):
    """Cubic mean load weighted by revolutions, F_m = (sum F^3 n / sum n)^(1/3), N.

    Parameters
    ----------
    forces_n, revolutions : ndarray, shape (..., phases)
        Axial load and revolutions of each phase; the mean is over the last axis.
    """
    f = np.abs(np.asarray(forces_n, dtype=float))
    n = np.asarray(revolutions, dtype=float)
    return (np.sum(f**3 * n, axis=-1) / np.sum(n, axis=-1)) ** (1.0 / 3.0)


def preloaded_nut_load_n(axial_load_n, preload_n):
    """Load on the loaded nut of a double-nut preload, N.

    F_1 = F_a0 (1 + F_a / (2^1.5 F_a0))^1.5 while F_a < 2^1.5 F_a0, else F_a
    (the preload is released). With no preload this is F_a.
    """
    fa = np.abs(np.asarray(axial_load_n, dtype=float))
    f0 = np.asarray(preload_n, dtype=float)
    safe = np.where(f0 > 0, f0, 1.0)
    loaded = safe * (1.0 + fa / (PRELOAD_RELEASE_RATIO * safe)) ** 1.5
    return np.where((f0 > 0) & (fa < PRELOAD_RELEASE_RATIO * f0), loaded, fa)

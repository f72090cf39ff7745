"""The paper's closed form for many candidates at once (the exact plan is in planning/).

* :func:`input_rooms` -- the drive and brake rooms of a forward move, u_high minus
  the start resistance and the stop resistance minus u_low, the array form of
  :attr:`Envelope.drive_room` / :attr:`Envelope.brake_room` (the resistances D +
  c_max + L_max and -D + c_min + L_min come from
  :func:`ballscrew_opt.envelope.forward_edge_terms`, the one place they are written);
* :func:`closed_form_times` and :func:`closed_form_required_input` -- the paper's
  eqs (24)-(26) and their inverse (22)-(23) for many candidates, from the
  vectorised formulas in :mod:`ballscrew_opt.closed_form`, with the rooms above
  (as :func:`ballscrew_opt.closed_form.required_input` treats friction and load).

The exact time-optimal move and its inverse (the smallest symmetric limit for a
required time) are :func:`ballscrew_opt.planning.exact.move_times` and
:func:`ballscrew_opt.planning.exact.required_symmetric_limit`, called batched.
"""

from __future__ import annotations

import numpy as np

from ballscrew_opt.closed_form import triangular_arrival_times, triangular_required_rooms
from ballscrew_opt.envelope import forward_edge_terms


def input_rooms(box, u_low, u_high):
    """Input left to start and to stop a forward move, for arrays of boxes.

    Parameters
    ----------
    box : PlantBox or PlantArrays
        The box written for a forward move (``box.mirrored()`` for a reverse one).
    u_low, u_high : array_like, input units (margin applied)

    Returns
    -------
    drive_room, brake_room : ndarray
        ``u_high - (D + c_max + L_max)`` and ``(-D + c_min + L_min) - u_low``.
    """
    e = forward_edge_terms(box)
    return (np.asarray(u_high, dtype=float) - e.resist_accelerate,
            e.resist_brake - np.asarray(u_low, dtype=float))


def closed_form_times(distance_rad, box, u_low, u_high, velocity_max_rad_s=np.inf):
    """The paper's t_min = max(t_hmin, t_lmin, t_vmin) (eqs 24-26), forward moves.

    Parameters
    ----------
    distance_rad : array_like, r > 0, rad
    box : PlantBox or PlantArrays
        Forward-written (the rooms of :func:`input_rooms`).
    u_low, u_high : array_like, input limits with the margin applied
    velocity_max_rad_s : array_like, default inf

    Returns
    -------
    ndarray, s
        inf where the axis cannot overcome the resistances.
    """
    drive, brake = input_rooms(box, u_low, u_high)
    ok = (drive > 0) & (brake > 0)
    beta_max, alpha_max = box.beta_max, box.alpha_max
    t_h, t_l, t_v = triangular_arrival_times(
        distance_rad, beta_max, alpha_max, np.where(ok, drive, 1.0), np.where(ok, brake, 1.0),
        velocity_max_rad_s,
    )
    # Strokes so small that 4 r beta (u - D) underflows (r < 1e-200 rad): the same
    # formulas with sqrt(r) taken apart (elsewhere bit for bit the shared ones).
    r = np.asarray(distance_rad, dtype=float)
    tiny = r < 1e-200
    if np.any(tiny):
        d, b = np.where(ok, drive, 1.0), np.where(ok, brake, 1.0)
        ra = r * np.asarray(alpha_max, dtype=float)
        root = np.sqrt(r) * np.sqrt(r * np.asarray(alpha_max, dtype=float) ** 2
                                    + 4.0 * np.asarray(beta_max, dtype=float) * d)
        t_h = np.where(tiny, (ra + root) / d, t_h)
        t_l = np.where(tiny, np.sqrt(r) * np.sqrt(4.0 * np.asarray(beta_max, dtype=float) / b),
                       t_l)
    return np.where(ok, np.maximum(np.maximum(t_h, t_l), t_v), np.inf)


def closed_form_required_input(distance_rad, box, arrival_time_s, feedback_margin=0.0,
                               velocity_max_rad_s=np.inf):
    """Smallest symmetric limit U of the paper's inverse (eqs 22-23), forward moves.

    Mirrors ``required_input(...).symmetric``: U = eta + max(start resistance +
    drive room, -stop resistance + brake room); inf where the triangular
    profile's peak 2 r / t_f exceeds the velocity limit.
    """
    r = np.asarray(distance_rad, dtype=float)
    t = np.asarray(arrival_time_s, dtype=float)
    e = forward_edge_terms(box)
    drive_room, brake_room = triangular_required_rooms(r, box.beta_max, box.alpha_max, t)
    u = feedback_margin + np.maximum(e.resist_accelerate + drive_room,
                                     brake_room - e.resist_brake)
    return np.where(2.0 * r / t > velocity_max_rad_s, np.inf, u)

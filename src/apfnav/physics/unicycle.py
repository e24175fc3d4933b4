"""Unicycle (differential-drive) kinematics: the controller and its exact integration.

Beyond the paper (its robots are holonomic points, ``q(k+1) = q(k) + dt·F(k)``). A unicycle
robot has a heading ``θ`` and moves forward along it at speed ``v`` while turning at rate
``ω``. The APF force ``F`` is read as the desired velocity (the holonomic robot would move by
``dt·F``), and the robot tracks it with this controller, over one step:

* heading error ``e``: the angle from the heading ``h = (cos θ, sin θ)`` to ``F``, in
  ``(-π, π]``, as ``atan2(h × F, h · F)``; no force (``F = 0``) means no command: the robot
  does not turn and brakes, as hard as ``max_accel`` allows (to a stop at once without it);
* speed ``v = h · F`` (the projection of ``F`` on the heading), clamped to
  ``[0, max_speed]`` (the robot never reverses), to ``max_step / dt`` and, with
  ``max_accel``, to within ``max_accel·dt`` of the previous speed;
* turn rate ``ω = e / dt`` (the heading that would face ``F`` after one step), clamped to
  ``[-max_turn_rate, max_turn_rate]``.

The pair ``(v, ω)`` is held for the step and integrated exactly: the robot drives along a
circular arc (a straight segment when ``ω = 0``), ``θ' = θ + ω·dt`` and the chord

    ``q' = q + v·dt·sinc(ω·dt/2)·(cos(θ + ω·dt/2), sin(θ + ω·dt/2))``

with ``sinc(a) = sin(a)/a`` (1 at 0), which is the closed form of the arc without the
cancellation of ``(v/ω)(sin θ' - sin θ)`` at small ``ω``.

Collisions of a path are checked on its chords; an arc lies within its *bulge*
``(chord / 2)·tan(|Δθ| / 4)`` (the sagitta) of its chord when ``|Δθ| <= π``, which the
scenario model enforces (``max_turn_rate·dt <= π``), so a clearance taken on the chord minus
the bulge is a conservative bound on the arc's.
"""

from __future__ import annotations

import math

import numba

__all__ = ["arc_bulge", "arc_step", "unicycle_command", "unicycle_step"]

_inline = numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
_jit = numba.njit(cache=True, nogil=True, error_model="numpy")


@_inline
def unicycle_command(
    fx: float,
    fy: float,
    theta: float,
    v_prev: float,
    dt: float,
    max_speed: float,
    max_turn_rate: float,
    max_accel: float,
    max_step: float,
) -> tuple[float, float]:
    """Speed and turn rate ``(v, ω)`` that track the desired velocity ``F`` (compiled scalar).

    Parameters
    ----------
    fx, fy : float
        The APF force, read as the desired velocity.
    theta : float
        The heading, radians.
    v_prev : float
        The speed of the previous step (0 at the start).
    dt : float
        The step.
    max_speed, max_turn_rate : float
        Limits (``inf``: none).
    max_accel : float
        Largest change of speed per unit time (``inf``: none).
    max_step : float
        Longest distance per step (``inf``: none).

    Returns
    -------
    tuple of float
        ``(v, ω)``: ``0 <= v <= max_speed``, ``|ω| <= max_turn_rate`` and, with
        ``max_accel``, ``|v - v_prev| <= max_accel·dt`` (for ``v_prev <= max_speed``).
    """
    if fx == 0.0 and fy == 0.0:  # no command: brake along the heading, within max_accel
        if max_accel < math.inf:
            return max(v_prev - max_accel * dt, 0.0), 0.0
        return 0.0, 0.0
    hx = math.cos(theta)
    hy = math.sin(theta)
    along = hx * fx + hy * fy
    error = math.atan2(hx * fy - hy * fx, along)
    v = max(along, 0.0)
    v = min(v, max_speed, max_step / dt)
    if max_accel < math.inf:
        v = min(max(v, v_prev - max_accel * dt), v_prev + max_accel * dt)
        v = min(max(v, 0.0), max_speed)
    omega = error / dt
    omega = min(max(omega, -max_turn_rate), max_turn_rate)
    return v, omega


@_inline
def arc_step(
    x: float, y: float, theta: float, v: float, omega: float, dt: float
) -> tuple[float, float, float]:
    """Drive for ``dt`` at constant ``(v, ω)`` from ``(x, y, θ)``: exact arc (compiled scalar).

    Parameters
    ----------
    x, y, theta : float
        Pose at the start of the step.
    v, omega : float
        Speed and turn rate.
    dt : float
        The step.

    Returns
    -------
    tuple of float
        ``(x', y', θ')``.
    """
    half = 0.5 * omega * dt
    scale = math.sin(half) / half if half != 0.0 else 1.0
    chord = v * dt * scale
    mid = theta + half
    return x + chord * math.cos(mid), y + chord * math.sin(mid), theta + omega * dt


@_inline
def arc_bulge(chord: float, turn: float) -> float:
    """Largest distance of an arc from its chord (the sagitta), for ``|turn| <= π``.

    Parameters
    ----------
    chord : float
        Length of the chord.
    turn : float
        Heading change over the arc, radians.

    Returns
    -------
    float
        ``(chord / 2)·tan(|turn| / 4)``.
    """
    return 0.5 * chord * math.tan(0.25 * abs(turn))


@_jit
def unicycle_step(
    x: float,
    y: float,
    theta: float,
    v_prev: float,
    fx: float,
    fy: float,
    dt: float,
    max_speed: float,
    max_turn_rate: float,
    max_accel: float = math.inf,
    max_step: float = math.inf,
) -> tuple[float, float, float, float]:
    """One controlled step of a unicycle toward the desired velocity ``F`` (compiled).

    The controller of :func:`unicycle_command` and the arc of :func:`arc_step`, the same code
    as the simulation loop runs.

    Parameters
    ----------
    x, y, theta : float
        Pose.
    v_prev : float
        Previous speed.
    fx, fy : float
        The force (desired velocity).
    dt, max_speed, max_turn_rate, max_accel, max_step : float
        As in :func:`unicycle_command`.

    Returns
    -------
    tuple of float
        ``(x', y', θ', v)``.

    Examples
    --------
    Facing +x, the force along +y: no forward speed, a quarter turn limited to 0.5 rad/s.

    >>> x, y, th, v = unicycle_step(0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 2.0, 0.5)
    >>> (x, y, th, v)
    (0.0, 0.0, 0.5, 0.0)
    """
    v, omega = unicycle_command(
        fx, fy, theta, v_prev, dt, max_speed, max_turn_rate, max_accel, max_step
    )
    nx, ny, nth = arc_step(x, y, theta, v, omega, dt)
    return nx, ny, nth, v

"""Object-centred success: what happened to the object, against the demonstrated object path.

Every criterion is measured on the history recorded at each control tick since the last reset, in
the palm frame, over the *grip window* ``[t_grip, t_release]`` of the demonstration
(:data:`teleop.manip.demo.GRIP_TAU`, :data:`~teleop.manip.demo.RELEASE_TAU`), unless said otherwise.
"Δ" is the change since ``t_grip``; the *gain* of a measured series ``a`` on a demonstrated one ``b``
is ``Σ a·b / Σ b·b`` (1 = the demonstrated motion, 0 = none, < 0 the wrong way):

=========== ======= ============================================================= ===================
motion      kind    progress (0–1)                                                success
=========== ======= ============================================================= ===================
pinch       hold    fraction of the window with the bead within :data:`HOLD_TOL`  progress ≥ 0.9
squeeze     hold    the same for the bulb                                         progress ≥ 0.9
dyn. tripod carry   gain of the pen's Δposition on the demonstrated loops        progress ≥ 0.5
index_roll  carry   gain of the bead's Δposition on its demonstrated roll        progress ≥ 0.5
full_roll   carry   gain of the ball's Δposition on its path across the fingers  progress ≥ 0.5
twiddle     turn    gain of the nut's screw angle on the demonstrated angle      progress ≥ 0.5
rock        turn    gain of the lid's hinge angle on the demonstrated ±12°       progress ≥ 0.5
radial_roll turn    gain of the thread's angle on the angle rolled without       progress ≥ 0.5
                    slipping by the demonstrated thumb travel (demonstrated angle
                    × demonstrated radius / the thread's radius)
rotary_step step    the dial's angle at the end / the demonstrated 40°            progress ≥ 0.5 and
                                                                                  gain ≥ 0.25
linear_step step    the pencil's travel along its slide at the end / the          progress ≥ 0.5 and
                    demonstrated travel                                           gain ≥ 0.25
=========== ======= ============================================================= ===================

Carry, turn and step also need the *shape* of the motion: the cosine between the measured and the
demonstrated series (the increments for the steps) at least :data:`SUCCESS_SHAPE`.

For the steps, the gain of the object's increments over :data:`STEP_LAG_TICKS` ticks on the
demonstrated ones (over the grip window) checks that the object moved in the demonstrated steps, not
by a steady drift.

Progress is clipped to [0, 1]. Any failure fails the motion (``success = False``), whichever the
progress. Failures (:meth:`ManipulationTask.failed`), checked at every tick:

- ``"dropped"``: during the grip window, a free object farther than :data:`DROP_DIST` × scale from its
  demonstrated position or below the palm by more than :data:`DROP_DIST` (after the window the
  demonstration lets the object go);
- ``"ejected"``: the object faster than :data:`EJECT_SPEED` or farther than :data:`EJECT_DIST` ×
  the hand length from the palm frame's origin;
- ``"penetration"``: an object–hand contact deeper than :data:`PENETRATION_MAX` in the grip window
  (the rest posture may overlap the object at the start: the primitives do not plan the rest posture
  around it, and the contacts push the finger out within a few steps).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = [
    "DROP_DIST",
    "EJECT_DIST",
    "EJECT_SPEED",
    "HOLD_TOL",
    "KINDS",
    "PENETRATION_MAX",
    "SUCCESS_GAIN",
    "SUCCESS_HOLD",
    "SUCCESS_SHAPE",
    "SuccessReport",
    "cosine",
    "evaluate",
    "evaluate_before_grip",
    "gain",
]

HOLD_TOL = 0.008
"""Distance (m, × scale) within which a held object counts as at its demonstrated position."""
DROP_DIST = 0.03
"""Distance (m) from the demonstrated position (× scale) beyond which a held free object is dropped."""
EJECT_SPEED = 2.0
"""Object speed (m/s) beyond which it is ejected."""
EJECT_DIST = 1.5
"""Distance from the palm origin, in hand lengths, beyond which the object is ejected."""
PENETRATION_MAX = 0.005
"""Deepest allowed object–hand contact penetration, metres."""
SUCCESS_HOLD = 0.9
SUCCESS_GAIN = 0.5
SUCCESS_STEP_GAIN = 0.25
SUCCESS_SHAPE = 0.5
"""Least cosine between the object's measured and demonstrated motion (carry, turn, step): the object
must move *like* the demonstration, not merely have a positive projection on it (a random push that
turns a dial back and forth a lot has a large gain by chance, but a small cosine)."""
STEP_LAG_TICKS = 10
KINDS = {
    "pinch": "hold",
    "squeeze": "hold",
    "dynamic_tripod": "carry",
    "index_roll": "carry",
    "full_roll": "carry",
    "twiddle": "turn",
    "rock": "turn",
    "radial_roll": "turn",
    "rotary_step": "step",
    "linear_step": "step",
}
"""Motion name → the kind of its criterion (module docstring)."""


class SuccessReport(NamedTuple):
    """The object-centred outcome of a motion since the last reset.

    Attributes:
        success: the criterion met and no failure.
        progress: 0–1, the fraction of the demonstrated object motion achieved (module docstring).
        failure: ``"dropped"``, ``"ejected"``, ``"penetration"`` or ``None``.
        metrics: per-motion measured quantities (e.g. ``turned_deg`` and ``target_deg``), plus
            ``max_penetration_mm`` and ``max_error_mm`` (largest distance from the demonstrated
            position in the grip window).
    """

    success: bool
    progress: float
    failure: str | None
    metrics: dict[str, float]


def cosine(a: np.ndarray, b: np.ndarray) -> float:
    """``Σ a·b / √(Σ a·a · Σ b·b)`` of series ``a``, ``b`` ((n,) or (n, k)); 0 if either is zero."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    den = float(np.sqrt(np.sum(a * a) * np.sum(b * b)))
    return float(np.sum(a * b) / den) if den > 0 else 0.0


def gain(a: np.ndarray, b: np.ndarray) -> float:
    """``Σ a·b / Σ b·b`` of series ``a``, ``b`` ((n,) or (n, k)); 0 if ``b`` is zero."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    den = float(np.sum(b * b))
    return float(np.sum(a * b) / den) if den > 0 else 0.0


def evaluate(
    motion: str,
    t: np.ndarray,
    pos: np.ndarray,
    value: np.ndarray | None,
    demo_pos: np.ndarray,
    demo_value: np.ndarray | None,
    window: tuple[float, float],
    *,
    scale: float,
    failure: str | None,
    max_penetration: float,
) -> SuccessReport:
    """The criterion of ``motion`` on a recorded history (module docstring).

    Args:
        motion: the motion name.
        t: (n,) seconds of the recorded ticks.
        pos: (n, 3) object positions, palm frame, m.
        value: (n,) the object's joint value (hinge angle rad, slide m), ``None`` for a free object.
        demo_pos: (n, 3) demonstrated positions at ``t``.
        demo_value: (n,) the demonstrated joint value at ``t`` (``None`` for a free object).
        window: (t_grip, t_release) s.
        scale: the hand's length / the human's.
        failure: the first failure seen, or ``None``.
        max_penetration: deepest contact seen, m.
    """
    kind = KINDS[motion]
    metrics: dict[str, float] = {"max_penetration_mm": 1e3 * max_penetration}
    if len(t) == 0:
        return SuccessReport(False, 0.0, failure, metrics)
    in_win = (t >= window[0]) & (t <= window[1])
    err = np.linalg.norm(pos - demo_pos, axis=1)
    metrics["max_error_mm"] = 1e3 * float(err[in_win].max(initial=0.0))
    k0 = int(np.argmax(t >= window[0])) if np.any(t >= window[0]) else len(t) - 1
    if kind == "hold":
        progress = float(np.mean(err[in_win] <= HOLD_TOL * scale)) if in_win.any() else 0.0
        metrics["held_fraction"] = progress
        ok = progress >= SUCCESS_HOLD
    elif kind == "carry":
        a, b = pos[in_win] - pos[k0], demo_pos[in_win] - demo_pos[k0]
        g = gain(a, b)
        metrics["gain"] = g
        metrics["shape"] = shape = cosine(a, b)
        metrics["travel_mm"] = 1e3 * float(np.linalg.norm(a, axis=1).max(initial=0.0))
        metrics["target_mm"] = 1e3 * float(np.linalg.norm(b, axis=1).max(initial=0.0))
        progress = float(np.clip(g, 0.0, 1.0))
        ok = progress >= SUCCESS_GAIN and shape >= SUCCESS_SHAPE
    else:
        if value is None or demo_value is None:  # pragma: no cover - jointed objects only
            raise ValueError(f"motion {motion!r} needs the object's joint value")
        unit, name = (1e3, "mm") if motion == "linear_step" else (np.rad2deg(1.0), "deg")
        label = "travel" if motion == "linear_step" else "turned"
        if kind == "turn":
            a, b = value[in_win] - value[k0], demo_value[in_win] - demo_value[k0]
            g = gain(a, b)
            metrics["gain"] = g
            metrics["shape"] = shape = cosine(a, b)
            metrics[f"{label}_{name}"] = unit * float(np.ptp(a)) if a.size else 0.0
            metrics[f"target_{name}"] = unit * float(np.ptp(b)) if b.size else 0.0
        else:
            a, b = value[-1] - value[0], demo_value[-1] - demo_value[0]
            g = float(a / b) if b != 0 else 0.0
            lag = STEP_LAG_TICKS
            va, vb = value[in_win], demo_value[in_win]
            da, db = (va[lag:] - va[:-lag], vb[lag:] - vb[:-lag]) if va.size > lag else (va[:0], vb[:0])
            follows = gain(da, db)
            metrics["gain"] = follows
            metrics["shape"] = shape = cosine(da, db)
            metrics[f"{label}_{name}"] = unit * float(a)
            metrics[f"target_{name}"] = unit * float(b)
        progress = float(np.clip(g, 0.0, 1.0))
        ok = (
            progress >= SUCCESS_GAIN
            and shape >= SUCCESS_SHAPE
            and (kind == "turn" or follows >= SUCCESS_STEP_GAIN)
        )
    return SuccessReport(bool(ok and failure is None), progress, failure, metrics)


def evaluate_before_grip(
    motion: str,
    value: tuple[float, float] | None,
    demo_value: tuple[float, float] | None,
    *,
    failure: str | None,
    max_penetration: float,
) -> SuccessReport:
    """:func:`evaluate` of a non-empty history whose ticks all precede the grip window, without it.

    With no tick in the window every windowed measure is that of empty series (0), and only a step's
    progress and travel, from the first and last ticks, remain: the values :func:`evaluate` returns.

    Args:
        motion: the motion name.
        value: the object's joint value at the first and the last tick, ``None`` for a free object.
        demo_value: the demonstrated joint value at those ticks (``None`` for a free object).
        failure: the first failure seen, or ``None``. ``max_penetration``: deepest contact seen, m.
    """
    kind = KINDS[motion]
    metrics: dict[str, float] = {"max_penetration_mm": 1e3 * max_penetration, "max_error_mm": 0.0}
    if kind == "hold":
        metrics["held_fraction"] = 0.0
        return SuccessReport(False, 0.0, failure, metrics)
    if kind == "carry":
        metrics.update(gain=0.0, shape=0.0, travel_mm=0.0, target_mm=0.0)
        return SuccessReport(False, 0.0, failure, metrics)
    if value is None or demo_value is None:  # pragma: no cover - jointed objects only
        raise ValueError(f"motion {motion!r} needs the object's joint value")
    unit, name = (1e3, "mm") if motion == "linear_step" else (np.rad2deg(1.0), "deg")
    label = "travel" if motion == "linear_step" else "turned"
    metrics["gain"] = metrics["shape"] = 0.0
    if kind == "turn":
        metrics[f"{label}_{name}"] = metrics[f"target_{name}"] = 0.0
        return SuccessReport(False, 0.0, failure, metrics)
    a, b = value[1] - value[0], demo_value[1] - demo_value[0]
    g = float(a / b) if b != 0 else 0.0
    metrics[f"{label}_{name}"] = unit * float(a)
    metrics[f"target_{name}"] = unit * float(b)
    return SuccessReport(False, float(np.clip(g, 0.0, 1.0)), failure, metrics)

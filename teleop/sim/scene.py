"""Poses of the motion objects and of the demonstrator's body in the desk scene (``sim_assets``).

Every object of :data:`him.motions.MOTIONS` is a mocap body named after the object (``"pen"``), so a
scripted pose trajectory drives it through ``data.mocap_pos`` / ``data.mocap_quat``. The pose written
in the MJCF is the object's *parked* pose, under the desk top where the Kinect cannot see it; a
primitive places its own object and parks the others. Poses are in the world frame (metres, unit
quaternions ``(w, x, y, z)``). The functions write the mocap state only: call ``mujoco.mj_forward``
(or step) before rendering or reading ``data.xpos``.

The demonstrator (mocap bodies ``person``, ``person_upper_arm``, ``person_forearm`` of
``sim_assets/scene.xml``) follows the hand with :func:`place_person`: the torso at the subject's body
distance behind the wrist, the right arm a two-link chain from the shoulder to the wrist with the
elbow down and out, its segment lengths the 50th-percentile adult ones of Pheasant & Haslegrave,
Bodyspace (3rd ed., 2006) scaled by the subject's hand length.
"""

from __future__ import annotations

from collections.abc import Iterable

import mujoco
import numpy as np
import numpy.typing as npt

from him._validation import format_choices
from him.errors import InvalidInputError
from him.motions import MOTIONS
from teleop.sim.validation import as_float_array, as_mj_data, as_mj_model

__all__ = [
    "BODY_DISTANCE_RANGE",
    "OBJECT_NAMES",
    "PERSON_BODIES",
    "object_names",
    "park_objects",
    "place_object",
    "place_person",
]

OBJECT_NAMES: tuple[str, ...] = tuple(dict.fromkeys(m.object for m in MOTIONS))
"""The objects of the ten motions, in motion order without repeats (``bead``, ``pen``, …)."""


def object_names(model: mujoco.MjModel) -> tuple[str, ...]:
    """The names of :data:`OBJECT_NAMES` that are mocap bodies of ``model``, in that order.

    ``model`` is a ``mujoco.MjModel`` or a :class:`teleop.HandModel` (its ``model`` is used).
    """
    model = as_mj_model(model)
    out = []
    for name in OBJECT_NAMES:
        body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
        if body >= 0 and model.body_mocapid[body] >= 0:
            out.append(name)
    return tuple(out)


def _mocap_id(model: mujoco.MjModel, name: object) -> int:
    valid = object_names(model)
    if not isinstance(name, str) or name not in valid:
        raise InvalidInputError(
            f"unknown object {name!r}; expected one of: {format_choices(valid) or '(none in this model)'}"
        )
    body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
    return int(model.body_mocapid[body])


def place_object(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    name: str,
    pos: npt.ArrayLike,
    quat: npt.ArrayLike = (1.0, 0.0, 0.0, 0.0),
) -> None:
    """Put object ``name`` at world position ``pos`` (3,) m with orientation ``quat`` (4,) (w, x, y, z).

    The quaternion is normalised. Long objects (pen, pencil, thread) lie along their body's z axis.

    Raises:
        InvalidInputError: for a ``model`` or ``data`` that is not a MuJoCo model or its data, an
            unknown object name (the message lists the objects of the model), a ``pos`` that is not 3
            finite numbers or a ``quat`` that is not 4 finite numbers of non-zero norm.
    """
    model = as_mj_model(model)
    data = as_mj_data(data, model)
    mid = _mocap_id(model, name)
    p = as_float_array(pos, "pos")
    q = as_float_array(quat, "quat")
    if p.shape != (3,) or not np.all(np.isfinite(p)):
        raise InvalidInputError(f"pos must be 3 finite numbers (metres), got {pos!r}")
    norm = float(np.linalg.norm(q)) if q.shape == (4,) else 0.0
    if q.shape != (4,) or not np.isfinite(norm) or norm < 1e-9:
        raise InvalidInputError(f"quat must be 4 finite numbers (w, x, y, z) of non-zero norm, got {quat!r}")
    data.mocap_pos[mid] = p
    data.mocap_quat[mid] = q / norm


def park_objects(
    model: mujoco.MjModel, data: mujoco.MjData, except_: str | Iterable[str] | None = None
) -> None:
    """Return every object to its parked pose (the pose in the MJCF, out of the camera's view).

    Args:
        except_: an object name or names to leave where they are (the object of the current motion).

    Raises:
        InvalidInputError: for a ``model`` or ``data`` that is not a MuJoCo model or its data, or an
            ``except_`` that is not a name or names of objects the model has.
    """
    model = as_mj_model(model)
    data = as_mj_data(data, model)
    keep: set[object]
    if except_ is None:
        keep = set()
    elif isinstance(except_, str):
        keep = {except_}
    else:
        try:
            keep = set(except_)
        except TypeError:
            raise InvalidInputError(
                f"except_ must be an object name, names or None, got {except_!r}"
            ) from None
    for name in keep:
        _mocap_id(model, name)
    for name in object_names(model):
        if name in keep:
            continue
        body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
        mid = model.body_mocapid[body]
        data.mocap_pos[mid] = model.body_pos[body]
        data.mocap_quat[mid] = model.body_quat[body]


PERSON_BODIES: tuple[str, ...] = ("person", "person_upper_arm", "person_forearm")
"""The mocap bodies of the demonstrator in ``sim_assets/scene.xml``."""
BODY_DISTANCE_RANGE: tuple[float, float] = (0.30, 0.45)
"""How far the chest is behind the wrist, metres (a hand held up in front of a seated person)."""
_CHEST_HALF_DEPTH = 0.125  # chest depth 0.25 m
_MIDLINE_OFFSET = 0.12  # the person's midline is this far to the left (world +x) of the right hand
_SHOULDER = np.array([-0.1825, 0.0, 0.275])  # right shoulder joint in the ``person`` frame (m)
_UPPER_ARM = 0.35  # shoulder–elbow length (m), for the reference hand length
_FOREARM = 0.27  # elbow–wrist length (m)
_REFERENCE_HAND = 0.19
_ELBOW_HINT = np.array([-0.4, 0.0, -1.0]) / np.hypot(0.4, 1.0)  # elbow down and out (the person's right)
_WRIST_BACK, _WRIST_DORSAL = 0.03, 0.008  # the forearm capsule ends this far proximal / dorsal (m)


def _mocap(model: mujoco.MjModel, name: str) -> int:
    body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
    if body < 0 or model.body_mocapid[body] < 0:
        raise InvalidInputError(f"the model has no mocap body {name!r}; load sim_assets/scene.xml")
    return body


def _segment(model: mujoco.MjModel, data: mujoco.MjData, body: int, a: np.ndarray, b: np.ndarray) -> None:
    """Pose ``body``'s capsule (along the body's z, centred) from ``a`` to ``b`` (world, m)."""
    axis = b - a
    length = float(np.linalg.norm(axis))
    z = axis / length
    quat = np.empty(4)
    mujoco.mju_quatZ2Vec(quat, z)
    mid = model.body_mocapid[body]
    data.mocap_pos[mid] = (a + b) / 2
    data.mocap_quat[mid] = quat
    model.geom_size[model.body_geomadr[body], 1] = length / 2


def place_person(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    wrist_pos: npt.ArrayLike,
    wrist_rot: npt.ArrayLike,
    body_distance: float = 0.36,
    hand_length: float = _REFERENCE_HAND,
) -> None:
    """Seat the demonstrator behind the hand and pose the right arm to reach its wrist.

    Args:
        model, data: the desk scene (``model``'s capsule half-lengths of the arm are rewritten).
        wrist_pos: (3,) world position of the wrist crease (the palm frame's origin), metres.
        wrist_rot: (3, 3) world rotation of the palm frame (x distal, y radial, z dorsal).
        body_distance: chest front behind the wrist along world +y, metres, within
            :data:`BODY_DISTANCE_RANGE`.
        hand_length: the subject's hand length, metres; the arm's segment lengths scale with it.

    The hand model's own forearm stub (geom ``forearm``) is moved to geom group 3, which the Kinect
    does not draw. The elbow solves the two-link chain shoulder → wrist in the plane of the
    shoulder–wrist line and a down-and-out direction; a wrist out of reach straightens the arm and
    stretches the forearm.

    Raises:
        InvalidInputError: a model without the person's mocap bodies, a non-finite or misshapen pose,
            or a body distance outside its range.
    """
    model = as_mj_model(model)
    data = as_mj_data(data, model)
    w = as_float_array(wrist_pos, "wrist_pos")
    r = as_float_array(wrist_rot, "wrist_rot")
    if w.shape != (3,) or r.shape != (3, 3) or not (np.all(np.isfinite(w)) and np.all(np.isfinite(r))):
        raise InvalidInputError(
            f"wrist_pos must be 3 finite numbers and wrist_rot a finite 3×3 rotation, got shapes "
            f"{w.shape} and {r.shape}"
        )
    lo, hi = BODY_DISTANCE_RANGE
    if not lo <= body_distance <= hi:
        raise InvalidInputError(f"body_distance must be within {lo}–{hi} m, got {body_distance!r}")
    torso, upper, fore = (_mocap(model, n) for n in PERSON_BODIES)
    stub = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "forearm")
    if stub >= 0:
        model.geom_group[stub] = 3  # the hand model's forearm stub: the person's forearm replaces it
    s = hand_length / _REFERENCE_HAND
    origin = np.array([w[0] + _MIDLINE_OFFSET, w[1] + body_distance + _CHEST_HALF_DEPTH, 0.0])
    data.mocap_pos[model.body_mocapid[torso]] = origin
    data.mocap_quat[model.body_mocapid[torso]] = (1.0, 0.0, 0.0, 0.0)
    shoulder = origin + _SHOULDER
    end = w - s * _WRIST_BACK * r[:, 0] + s * _WRIST_DORSAL * r[:, 2]
    a, b = s * _UPPER_ARM, s * _FOREARM
    d_vec = end - shoulder
    d = float(np.linalg.norm(d_vec))
    u = d_vec / d
    n = _ELBOW_HINT - (_ELBOW_HINT @ u) * u
    n /= np.linalg.norm(n)
    dc = float(np.clip(d, abs(a - b) + 1e-6, a + b - 1e-6))
    cos_a = (a * a + dc * dc - b * b) / (2 * a * dc)
    elbow = shoulder + a * cos_a * u + a * np.sqrt(max(0.0, 1 - cos_a**2)) * n
    _segment(model, data, upper, shoulder, elbow)
    _segment(model, data, fore, elbow, end)

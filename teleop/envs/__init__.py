"""Gymnasium environments of the hand and its physical objects, registered under the ``him`` namespace.

========================  ======================================================  ==================
id                        what                                                    max_episode_steps
========================  ======================================================  ==================
``him/HandPrimitive-v0``  continuous control of a hand performing one primitive   :data:`HAND_PRIMITIVE_STEPS`
                          on its physical object
``him/HIMTeleop-v0``      closed-loop evaluation of a recogniser: sEMG in,        :data:`HIM_TELEOP_STEPS`
                          one of ten motions or rest out, executed on a hand
========================  ======================================================  ==================

They are registered when :mod:`teleop` is imported. In a fresh interpreter that has imported only
Gymnasium, name the module in the id: ``gymnasium.make("teleop:him/HandPrimitive-v0")`` imports
:mod:`teleop` first (Gymnasium 1.x's way of loading third-party environments). The package also
declares :func:`register_envs` under Gymnasium's ``gymnasium.envs`` entry-point group, which
Gymnasium's releases before 1.0 call when they are imported; 1.x no longer reads that group.
Registration only records the ids: nothing of MuJoCo is built until an environment is made.

Modules: one file per environment version (``hand_primitive_v0``, ``him_teleop_v0``), the checks
of its arguments beside it (``hand_primitive_args``, ``him_teleop_args``); ``primitive_executor``
(the hand side of HIMTeleop: commands → primitives on the physical objects), ``rendering`` (colour
and Kinect-like depth frames of a task), ``policies`` (random, expert and recogniser policies, and
their evaluation over seeded episodes).
"""

from __future__ import annotations

__all__ = ["ENV_IDS", "HAND_PRIMITIVE_STEPS", "HIM_TELEOP_STEPS", "register_envs"]

HAND_PRIMITIVE_STEPS = 1000
"""Step limit of ``him/HandPrimitive-v0`` (10 s at its 100 Hz control rate; every primitive ends sooner)."""
HIM_TELEOP_STEPS = 1200
"""Step limit of ``him/HIMTeleop-v0`` (60 s at its 20 Hz decision rate)."""

ENV_IDS = ("him/HandPrimitive-v0", "him/HIMTeleop-v0")
"""Every registered id."""

_ENTRY_POINTS = {
    "him/HandPrimitive-v0": ("teleop.envs.hand_primitive_v0:HandPrimitiveEnv", HAND_PRIMITIVE_STEPS),
    "him/HIMTeleop-v0": ("teleop.envs.him_teleop_v0:HIMTeleopEnv", HIM_TELEOP_STEPS),
}


def register_envs() -> None:
    """Register :data:`ENV_IDS` with Gymnasium (idempotent: an id already registered is left as it is)."""
    import gymnasium

    for env_id, (entry_point, steps) in _ENTRY_POINTS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point=entry_point, max_episode_steps=steps)

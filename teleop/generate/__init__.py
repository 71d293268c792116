"""Data generation: the protocol, the demonstrator that performs it, data sets and snapshot pictures."""

from typing import TYPE_CHECKING

from him._lazy import attach

if TYPE_CHECKING:  # imported on first use at run time: see him._lazy
    from teleop.generate.live import GenerationStats, PerformedMotion, SimulatedSubject
    from teleop.generate.protocol import FRAME_MODES, PRESETS, Protocol, TrialPlan, get_preset

__all__ = [
    "FRAME_MODES",
    "PRESETS",
    "GenerationStats",
    "PerformedMotion",
    "Protocol",
    "SimulatedSubject",
    "TrialPlan",
    "get_preset",
]

__getattr__, __dir__ = attach(__name__, __file__)

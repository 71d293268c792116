"""The experiment's protocols, cross-session designs, adaptations and the paper's fold count.

A module without imports, so that the ``him`` command lists the choices without loading scikit-learn.
"""

__all__ = ["ADAPT_MODES", "DEFAULT_PROTOCOLS", "PAPER_SPLITS", "PROTOCOLS", "SESSION_PAIRS"]

PROTOCOLS: tuple[str, ...] = ("within", "loso", "cross-session")
"""Valid protocol names: within-subject k-fold CV (the paper's, k = 5), leave one subject out, and
train on one session of a subject, test on another (:data:`SESSION_PAIRS`)."""
DEFAULT_PROTOCOLS: tuple[str, ...] = ("within", "loso")
"""The protocols run when none is named (cross-session needs subjects recorded in several sessions)."""
SESSION_PAIRS: tuple[str, ...] = ("first", "all")
"""Cross-session designs: ``first`` trains on each subject's first session and tests on each later one
(the field's usual: a model calibrated once, used on later days); ``all`` takes every ordered pair of
sessions (train on a, test on b ≠ a)."""
PAPER_SPLITS = 5
"""Folds of the paper's within-subject cross-validation."""
ADAPT_MODES: tuple[str, ...] = ("none", "rescale", "recalibrate", "rescale+recalibrate")
"""Session adaptations of the cross-session protocol (module docstring)."""

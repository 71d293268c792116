"""The classifier of a recogniser, made by name: :func:`classifier_for` passes the RBF parameters to the
SVM methods (:data:`SVM_CLASSIFIERS`) and the node order to ADAG and DAG
(:func:`him.classify.baselines.make_classifier`)."""

from __future__ import annotations

from typing import Any

import numpy.typing as npt
from sklearn.base import BaseEstimator

from him._validation import format_choices
from him.classify.baselines import CLASSIFIER_NAMES, make_classifier
from him.errors import InvalidInputError

__all__ = ["SVM_CLASSIFIERS", "classifier_for"]

SVM_CLASSIFIERS: tuple[str, ...] = ("adag", "dag", "ovo", "ovr")
"""Classifiers that take the RBF parameters ``C`` and ``gamma``."""


def classifier_for(
    name: str,
    C: float = 1.0,
    gamma: float | str = "scale",
    order: npt.ArrayLike | None = None,
    **params: Any,
) -> BaseEstimator:
    """A new classifier by name (:data:`~him.classify.CLASSIFIER_NAMES`); ``C``/``gamma`` reach the SVM
    methods, ``order`` ADAG and DAG, ``params`` the factory. Raises InvalidInputError on unknown names."""
    if name not in CLASSIFIER_NAMES:
        raise InvalidInputError(
            f"unknown classifier {name!r}; expected one of: {format_choices(CLASSIFIER_NAMES)}"
        )
    kw = dict(params)
    if name in SVM_CLASSIFIERS:
        kw.update(C=C, gamma=gamma)
    if name in ("adag", "dag") and order is not None:
        kw["order"] = order
    return make_classifier(name, **kw)

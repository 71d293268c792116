"""How a :class:`~him.recognition.recognizer.Recognizer` is stored in a model file, and the checks on one
that was read.

* Per-pair SVM parameters (``classifier_params={"pair_params": {(a, b): (C, γ), …}}``) have tuple keys,
  which skops cannot store: :func:`encode_pair_params` writes them as a tuple of ``((a, b), (C, γ))``
  items, and :func:`restore_loaded` turns them back into the dict (ADAG and DAG read either form).
* :func:`restore_loaded` checks that a loaded object is a fitted Recognizer of the structure ``fit``
  builds (features → scale → the classifier its parameters name) with valid parameters, and re-runs the
  checks of the Kinect parameter dataclasses, which skops bypasses when it sets their fields.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from sklearn.pipeline import Pipeline

from him.errors import InvalidInputError, ModelCompatibilityError

__all__ = ["decode_pair_params", "encode_pair_params", "restore_loaded"]

_FITTED = ("pipeline_", "classes_", "class_names_", "n_channels_", "fs_")
_STEPS = ["features", "scale", "classifier"]


def encode_pair_params(params: Mapping[str, Any] | None) -> Mapping[str, Any] | None:
    """``params`` with a ``pair_params`` mapping turned into a tuple of items; ``params`` itself (the same
    object) when there is nothing to encode."""
    if not params or not isinstance(params.get("pair_params"), Mapping):
        return params
    items = tuple((tuple(k), tuple(v)) for k, v in params["pair_params"].items())
    return {**params, "pair_params": items}


def decode_pair_params(params: Mapping[str, Any] | None) -> Mapping[str, Any] | None:
    """The inverse of :func:`encode_pair_params`."""
    if not params or not isinstance(params.get("pair_params"), tuple):
        return params
    return {**params, "pair_params": {tuple(k): tuple(v) for k, v in params["pair_params"]}}


def _check_structure(model: Any) -> None:
    missing = [a for a in _FITTED if not hasattr(model, a)]
    if model.mode == "window" and not hasattr(model, "window_samples_"):
        missing.append("window_samples_")
    if missing:
        raise InvalidInputError(f"it lacks the fitted attribute(s) {', '.join(missing)}")
    expected = model._build()  # validates every parameter
    pipe = model.pipeline_
    if not isinstance(pipe, Pipeline) or [name for name, _ in pipe.steps] != _STEPS:
        raise InvalidInputError("its pipeline_ is not the Pipeline features → scale → classifier")
    for (name, got), (_, want) in zip(pipe.steps, expected.steps, strict=True):
        if type(got) is not type(want):
            raise InvalidInputError(
                f"its {name} step is a {type(got).__name__}, expected a {type(want).__name__}"
            )
    feats = pipe.named_steps["features"]
    if feats.modality != model.modality:
        raise InvalidInputError(f"its features are for {feats.modality!r}, the model for {model.modality!r}")


def restore_loaded(model: Any, path: Path) -> None:
    """Undo :func:`encode_pair_params` on a loaded Recognizer and check it (see the module docstring).

    Raises:
        ModelCompatibilityError: the model is not a fitted Recognizer as ``fit`` builds it, or one of
            its parameters is invalid (named in the message).
    """
    try:
        vars(model).setdefault("train_stride", 1)  # a file written before the parameter: every window
        model.classifier_params = decode_pair_params(model.classifier_params)
        if model.kinect_params is not None:
            seg = dataclasses.replace(model.kinect_params.segmentation)
            model.kinect_params = dataclasses.replace(model.kinect_params, segmentation=seg)
        _check_structure(model)
        clf = model.pipeline_.named_steps["classifier"]
        if isinstance(getattr(clf, "pair_params", None), tuple):
            clf.pair_params = decode_pair_params({"pair_params": clf.pair_params})["pair_params"]
        model.pipeline_.named_steps["features"].kinect_params = model.kinect_params
    except (InvalidInputError, AttributeError, TypeError, ValueError) as exc:
        raise ModelCompatibilityError(f"{path} does not hold a valid fitted Recognizer: {exc}") from None

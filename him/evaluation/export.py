"""results.json: an :class:`~him.evaluation.results.ExperimentResult` as plain JSON-able data."""

from __future__ import annotations

from typing import Any

import numpy as np

from him.classify.order import OrderSummary
from him.depth.features import KinectFeatureParams
from him.evaluation.intervals import Interval
from him.evaluation.results import ExperimentResult

__all__ = ["result_json"]


def _interval(i: Interval) -> dict[str, Any]:
    return {"low": i.low, "high": i.high, "method": i.method}


def _summary(s: OrderSummary) -> dict[str, Any]:
    return {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in s._asdict().items()}


def result_json(result: ExperimentResult) -> dict[str, Any]:
    """Plain JSON-able dict: config, trials (with sessions), class names, per method its rates, decision
    and trial counts, 95 % intervals (``ci95`` the one reported, and both kinds), decisions (and
    ``predictions`` per trial where each trial has at most one decision, else null), timing, and the
    node-order sensitivity."""
    methods = []
    for p, m, k in result.keys():
        d = result.decisions(p, m, k)
        ci = result.interval(p, m, k) if d.trial.size else None
        single = np.unique(d.trial).size == d.trial.size
        methods.append(
            {
                "protocol": p,
                "modality": m,
                "classifier": k,
                "accuracy": result.accuracy(p, m, k),
                "n_decisions": int(d.trial.size),
                "n_trials": int(np.unique(d.trial).size),
                "ci95": None if ci is None else _interval(ci.shown),
                "ci95_wilson": None if ci is None else _interval(ci.wilson),
                "ci95_cluster_bootstrap": None if ci is None else _interval(ci.cluster),
                "per_motion": result.per_motion(p, m, k).tolist(),
                "per_subject": result.per_subject(p, m, k).tolist(),
                "by_session_pair": [list(row) for row in result.by_session_pair(p, m, k)],
                "confusion": result.confusion(p, m, k).tolist(),
                "train_s": result.train_s(p, m, k),
                "predict_s": result.predict_s(p, m, k),
                "processing_s": result.processing_s(p, m, k),
                "decisions": {"trial": d.trial.tolist(), "y_pred": d.y_pred.tolist()},
                "predictions": result.predictions(p, m, k).tolist() if single else None,
            }
        )
    cfg = {k: v for k, v in result.config.__dict__.items() if k != "kinect_params"}
    cfg["kinect_params"] = repr(result.config.kinect_params or KinectFeatureParams())

    t = result.trials
    return {
        "config": cfg,
        "labels": result.labels.tolist(),
        "class_names": result.label_names,
        "subjects": result.subjects.tolist(),
        "trials": {
            "subject": t.subject.tolist(),
            "motion": t.motion.tolist(),
            "repetition": t.repetition.tolist(),
            "session": t.sessions.tolist(),
        },
        "timing": result.timing._asdict(),
        "methods": methods,
        "order_sensitivity": {
            p: {"dag": _summary(o.dag), "adag": _summary(o.adag)} for p, o in result.order.items()
        },
    }

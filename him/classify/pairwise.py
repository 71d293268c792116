"""DAG-SVM and ADAG-SVM: pairwise RBF SVMs combined by a decision graph (§2.2–2.3 of the paper).

Both estimators train the k(k−1)/2 pairwise RBF SVMs of one-versus-one and differ only in the graph
that combines their decision values (:mod:`him.classify.graphs`). By default one scikit-learn
``SVC(kernel="rbf", decision_function_shape="ovo")`` holds all pairs, so OvO (``SVC.predict``), DAG and
ADAG share one training; :meth:`~_PairwiseGraphClassifier.from_svc` wraps an SVC that is already
fitted. With ``pair_params`` every pair gets its own binary SVC with its own (C, γ), as the per-pair
search of :mod:`him.classify.search` returns; the graph then asks only the pairwise SVCs on each sample's
path (k−1 of them). :meth:`~_PairwiseGraphClassifier.predict_validated` is ``predict`` without the
estimator's own input checks, for callers that have already checked the rows (the recogniser's
per-window path).
"""

from __future__ import annotations

import copy
from collections.abc import Callable, Mapping
from typing import Any, ClassVar

import numpy as np
import numpy.typing as npt
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.svm import SVC
from sklearn.utils.multiclass import check_classification_targets
from sklearn.utils.validation import check_is_fitted, validate_data

from him._validation import format_choices
from him.classify.graphs import (
    GraphTrace,
    adag_predict,
    adag_predict_lazy,
    adag_trace,
    dag_predict,
    dag_predict_lazy,
    dag_trace,
    pair_list,
)
from him.classify.rbf_ovo import ovo_decision
from him.errors import InvalidInputError

__all__ = ["ADAGClassifier", "DAGClassifier", "python_label", "resolve_order"]

PairParams = Mapping[tuple[Any, Any], tuple[float, float | str]]


def resolve_order(order: npt.ArrayLike | None, classes: np.ndarray) -> np.ndarray:
    """Class indices (positions in the sorted ``classes``) of ``order``, a permutation of ``classes``.

    None gives the sorted order 0..k−1. Anything that is not a permutation of the class labels raises
    :class:`InvalidInputError` listing the classes.
    """
    k = len(classes)
    if order is None:
        return np.arange(k)
    o = np.asarray(order)
    ok = o.ndim == 1 and o.size == k
    if ok:
        idx = np.searchsorted(classes, o)
        idx = np.clip(idx, 0, k - 1)
        ok = bool(np.all(classes[idx] == o)) and np.unique(idx).size == k
    if not ok:
        raise InvalidInputError(
            f"order must be a permutation of the {k} classes ({format_choices(classes)}); "
            f"got {np.atleast_1d(o).tolist()}"
        )
    return idx.astype(np.intp)


def python_label(label: Any) -> Any:
    """A numpy scalar label as the Python value that dict keys written by hand use."""
    return label.item() if isinstance(label, np.generic) else label


class _PairwiseGraphClassifier(ClassifierMixin, BaseEstimator):
    """Pairwise RBF SVMs evaluated through a decision graph; subclasses name the graph.

    Parameters
    ----------
    C, gamma : penalty and RBF width of the shared SVC (Eq. 10–11); ``gamma`` as in :class:`~sklearn.svm.SVC`.
    order : node order of the graph, a permutation of the class labels; None: sorted classes.
    pair_params : None (one shared SVC), or ``{(class_a, class_b): (C, gamma)}`` for every pair of classes
        (either orientation of the key): one binary SVC per pair, trained on those two classes only.
    class_weight, cache_size, tol, max_iter, random_state : passed to every SVC.

    Attributes
    ----------
    classes_ : (k,) sorted labels. ``order_`` : (k,) node order as class indices.
    svc_ : the shared SVC, or None with ``pair_params``. ``pair_estimators_`` : list of the k(k−1)/2
        binary SVCs in pair order (0,1), (0,2), … (empty without ``pair_params``).
    n_evaluations_ : k − 1, the binary decisions taken per sample.
    n_iter_ : (k(k−1)/2,) solver iterations of each pairwise SVM.
    n_features_in_, feature_names_in_ : as in scikit-learn.
    """

    _graph: ClassVar[Callable[..., np.ndarray]]
    _graph_trace: ClassVar[Callable[..., GraphTrace]]
    _graph_lazy: ClassVar[Callable[..., np.ndarray]]

    def __init__(
        self,
        C: float = 1.0,
        gamma: float | str = "scale",
        order: npt.ArrayLike | None = None,
        pair_params: PairParams | None = None,
        class_weight: dict | str | None = None,
        cache_size: float = 200.0,
        tol: float = 1e-3,
        max_iter: int = -1,
        random_state: int | None = None,
    ) -> None:
        self.C = C
        self.gamma = gamma
        self.order = order
        self.pair_params = pair_params
        self.class_weight = class_weight
        self.cache_size = cache_size
        self.tol = tol
        self.max_iter = max_iter
        self.random_state = random_state

    def _make_svc(self, C: float, gamma: float | str, class_weight: dict | str | None) -> SVC:
        return SVC(
            kernel="rbf",
            C=C,
            gamma=gamma,
            decision_function_shape="ovo",
            class_weight=class_weight,
            cache_size=self.cache_size,
            tol=self.tol,
            max_iter=self.max_iter,
            random_state=self.random_state,
        )

    def fit(self, X: npt.ArrayLike, y: npt.ArrayLike) -> _PairwiseGraphClassifier:
        """Fit the pairwise SVMs on X (n_samples, n_features) and labels y (n_samples,)."""
        X, y = validate_data(self, X, y)
        check_classification_targets(y)
        classes = np.unique(y)
        name = type(self).__name__
        if classes.size < 2:
            raise InvalidInputError(f"{name} needs at least 2 classes; got 1 class ({classes[0]!r})")
        self.classes_ = classes
        self.order_ = resolve_order(self.order, classes)
        self.n_evaluations_ = classes.size - 1
        if self.pair_params is None:
            self.svc_ = self._make_svc(self.C, self.gamma, self.class_weight).fit(X, y)
            self.pair_estimators_ = []
            self.n_iter_ = self.svc_.n_iter_
            return self
        self.svc_ = None
        params = self._pair_params(classes)
        self.pair_estimators_ = []
        for (a, b), (c_ab, gamma_ab) in zip(pair_list(classes.size), params, strict=True):
            ca, cb = classes[a], classes[b]
            mask = (y == ca) | (y == cb)
            cw = self.class_weight
            if isinstance(cw, Mapping):
                cw = {c: cw[c] for c in (ca, cb) if c in cw}
            self.pair_estimators_.append(self._make_svc(c_ab, gamma_ab, cw).fit(X[mask], y[mask]))
        self.n_iter_ = np.concatenate([m.n_iter_ for m in self.pair_estimators_])
        return self

    def _pair_params(self, classes: np.ndarray) -> list[tuple[float, float | str]]:
        given = dict(self.pair_params)
        out, missing = [], []
        for a, b in pair_list(classes.size):
            ca, cb = python_label(classes[a]), python_label(classes[b])
            key = (ca, cb) if (ca, cb) in given else (cb, ca)
            if key not in given:
                missing.append((ca, cb))
                continue
            out.append(tuple(given.pop(key)))
        if missing or given:
            raise InvalidInputError(
                f"pair_params must hold one (C, gamma) for each of the {len(out) + len(missing)} pairs of "
                f"classes {format_choices(classes)}; missing {missing[:5]}{' …' if len(missing) > 5 else ''}"
                f"{'' if not given else f', unknown {list(given)[:5]}'}"
            )
        return out

    @classmethod
    def from_svc(cls, svc: SVC, order: npt.ArrayLike | None = None) -> _PairwiseGraphClassifier:
        """A fitted classifier that evaluates the graph on the pairwise values of ``svc``, an already
        fitted RBF :class:`~sklearn.svm.SVC` (any ``decision_function_shape``; it is not modified)."""
        if not isinstance(svc, SVC):
            raise InvalidInputError(f"from_svc needs a fitted sklearn.svm.SVC; got {type(svc).__name__}")
        check_is_fitted(svc)
        if svc.kernel != "rbf":
            raise InvalidInputError(f"from_svc needs an RBF SVC; got kernel={svc.kernel!r}")
        p = svc.get_params()
        est = cls(
            C=p["C"],
            gamma=p["gamma"],
            order=order,
            class_weight=p["class_weight"],
            cache_size=p["cache_size"],
            tol=p["tol"],
            max_iter=p["max_iter"],
            random_state=p["random_state"],
        )
        est.svc_ = copy.copy(svc).set_params(decision_function_shape="ovo")
        est.pair_estimators_ = []
        est.n_iter_ = svc.n_iter_
        est.classes_ = svc.classes_
        est.order_ = resolve_order(order, svc.classes_)
        est.n_evaluations_ = svc.classes_.size - 1
        est.n_features_in_ = svc.n_features_in_
        if hasattr(svc, "feature_names_in_"):
            est.feature_names_in_ = svc.feature_names_in_
        return est

    def pairwise_decision_function(self, X: npt.ArrayLike) -> np.ndarray:
        """Pairwise decision values, (n_samples, k(k−1)/2), columns (0,1), (0,2), …, (k−2,k−1) over
        ``classes_``; a value >= 0 votes for the lower class of the pair (also for k = 2, where
        scikit-learn's binary sign convention is flipped back to this one).

        (``decision_function`` is deliberately not defined: scikit-learn requires it to be
        (n_samples, k) with argmax equal to ``predict``, which pairwise values are not.)
        """
        check_is_fitted(self)
        X = validate_data(self, X, reset=False)
        if self.svc_ is not None:
            d = ovo_decision(self.svc_, X)  # a few rows of an RBF SVC, when every sign is certain
            if d is None:
                d = self.svc_.decision_function(X)
            return -d[:, None] if self.classes_.size == 2 else d
        return np.column_stack([-m.decision_function(X) for m in self.pair_estimators_])

    def predict(self, X: npt.ArrayLike) -> np.ndarray:
        """Class labels (n_samples,) from the decision graph over the pairwise values."""
        check_is_fitted(self)
        return self.predict_validated(validate_data(self, X, reset=False))

    def predict_validated(self, X: np.ndarray) -> np.ndarray:
        """:meth:`predict` of rows already checked: the same labels, without this estimator's checks.

        The fitted SVCs still check what they receive (finiteness, feature count), at the cost of one
        call for all pairs with the shared SVC, or one per pair on the samples' paths with
        ``pair_params``; a few rows of a shared RBF SVC take :func:`him.classify.rbf_ovo.ovo_decision`
        instead (the same labels, a tenth of the time).

        Args:
            X: (n_samples, n_features_in_) float64 rows of a fitted classifier, C-contiguous (other
                arrays are converted by the SVCs, at a copy's cost).

        Returns:
            (n_samples,) labels from ``classes_``.
        """
        if self.svc_ is not None:
            d = ovo_decision(self.svc_, X)  # a few rows of an RBF SVC, when every sign is certain
            if d is None:
                d = self.svc_.decision_function(X)
            return self.classes_[
                type(self)._graph(-d[:, None] if self.classes_.size == 2 else d, self.order_)
            ]
        models = self.pair_estimators_

        def pair_decision(col: int, rows: np.ndarray) -> np.ndarray:
            return -models[col].decision_function(X if rows.size == X.shape[0] else X[rows])

        idx = type(self)._graph_lazy(pair_decision, X.shape[0], self.classes_.size, self.order_)
        return self.classes_[idx]

    def decision_path(self, X: npt.ArrayLike) -> GraphTrace:
        """The nodes evaluated for each sample, as class labels: prediction (n,), pairs (n, k−1, 2),
        winners (n, k−1)."""
        check_is_fitted(self)
        t = type(self)._graph_trace(self.pairwise_decision_function(X), self.order_)
        c = self.classes_
        return GraphTrace(c[t.prediction], c[t.pairs], c[t.winners])


class DAGClassifier(_PairwiseGraphClassifier):
    """DAG-SVM (Platt et al. 2000): list elimination, first against last, the loser leaves; k−1
    evaluations. See :class:`_PairwiseGraphClassifier` for parameters; ties (decision value 0) go to
    the lower class index (Eq. 4)."""

    _graph = staticmethod(dag_predict)
    _graph_trace = staticmethod(dag_trace)
    _graph_lazy = staticmethod(dag_predict_lazy)


class ADAGClassifier(_PairwiseGraphClassifier):
    """ADAG-SVM (Kijsirikul & Ussivakul 2002; the paper's Figure 3): classes paired in node order,
    winners re-paired level by level, an unpaired class passes up; k−1 evaluations in ⌈log2 k⌉ levels.
    See :class:`_PairwiseGraphClassifier` for parameters; ties (decision value 0) go to the lower index."""

    _graph = staticmethod(adag_predict)
    _graph_trace = staticmethod(adag_trace)
    _graph_lazy = staticmethod(adag_predict_lazy)

"""Label and confidence of a fitted classifier for each row of (scaled) features.

The online recogniser votes over windows and rejects votes it is not sure of, so every classifier of
:data:`him.classify.CLASSIFIER_NAMES` must say how sure it is of each window, as a number in [0, 1]:

* ``adag``, ``dag``, ``ovo`` (pairwise RBF SVMs): the winner's smallest margin over its k−1 rivals,
  ``m = min_j s_j · d_(w,j)``, the pairwise decision values signed towards the winner ``w`` (a value
  ≥ 0 votes for the lower class of a pair, Eq. 4), in units of the SVM margin; the confidence is
  ``clip((1 + m) / 2, 0, 1)``: 0.5 when the closest pairwise SVM is undecided, 1 when the winner
  clears every rival by at least the margin, below 0.5 when some pairwise SVM prefers a rival (ADAG
  and DAG may still pick the winner, as they ask only the pairs on their path). All k−1 pairs of the
  winner are asked, not only the path's. The label is the classifier's own (the graph's for ADAG /
  DAG, libsvm's vote for OvO). On the synthetic ``paper`` data this margin ranks right and wrong
  windows better than the share of pairwise votes won (which is 1 for 95 % of windows).
* ``ovr`` (one-versus-rest SVMs): the share of the k binary SVMs that agree with the answer: the
  winner's SVM says "this class" (decision value > 0) and every other says "not mine" (< 0).
* ``knn``: the share of the k nearest neighbours that carry the predicted label.
* ``lda``: the posterior probability of the predicted class.
* ``fcm``, ``fcm_seeded``: the summed fuzzy membership of the clusters named with the predicted label.
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np
from sklearn.discriminant_analysis import LinearDiscriminantAnalysis
from sklearn.multiclass import OneVsRestClassifier
from sklearn.neighbors import KNeighborsClassifier
from sklearn.svm import SVC

from him.classify.fcm import FuzzyCMeansClassifier
from him.classify.graphs import n_classes_from_pairs, pair_index_table, pair_list
from him.classify.pairwise import ADAGClassifier, DAGClassifier
from him.errors import InvalidInputError

__all__ = ["RBFPairwise", "WindowClassifier", "classify_with_confidence", "pairwise_margin"]


def pairwise_margin(decision: np.ndarray, winner: np.ndarray) -> np.ndarray:
    """The smallest pairwise decision value of class index ``winner`` against its rivals, signed so
    that > 0 means the winner wins that pair.

    Args:
        decision: (n, k(k−1)/2) pairwise decision values in the column order (0,1), (0,2), …; a value
            ≥ 0 votes for the lower class of the pair.
        winner: (n,) class indices.

    Returns:
        (n,) float64, in units of the SVM margin.
    """
    k = n_classes_from_pairs(decision.shape[1])
    rivals = np.arange(k)[None, :]
    cols = _pair_table(k)[winner]  # (n, k); −1 on the winner itself
    values = np.take_along_axis(decision, np.maximum(cols, 0), axis=1)
    signed = np.where(rivals > winner[:, None], values, -values)
    return np.where(cols >= 0, signed, np.inf).min(axis=1)


@functools.lru_cache(maxsize=16)
def _pair_table(k: int) -> np.ndarray:
    table = pair_index_table(k)
    table.flags.writeable = False
    return table


def _margin_confidence(decision: np.ndarray, winner: np.ndarray) -> np.ndarray:
    return np.clip((1.0 + pairwise_margin(decision, winner)) / 2.0, 0.0, 1.0)


class RBFPairwise:
    """Pairwise decision values of a fitted RBF :class:`~sklearn.svm.SVC`, computed in numpy.

    The same sums as libsvm's, ``d_p(z) = Σ_s c_ps · exp(−γ ‖z − sv_s‖²) + b_p``, with the squared
    distances as ``‖z‖² + ‖sv‖² − 2 z·sv`` (libsvm's form too), one matrix product for all pairs. For a
    single window this skips scikit-learn's per-call input validation, which costs more than the
    kernel itself. Columns as :func:`pairwise_margin` expects (a value ≥ 0 votes for the lower
    class, also for k = 2).

    Args:
        svc: a fitted RBF SVC (any ``decision_function_shape``).
    """

    def __init__(self, svc: SVC) -> None:
        k = svc.classes_.size
        sv = np.asarray(svc.support_vectors_, dtype=np.float64)
        coef = np.asarray(svc.dual_coef_, dtype=np.float64)
        offsets = np.concatenate([[0], np.cumsum(svc.n_support_)])
        pairs = pair_list(k)
        c = np.zeros((len(pairs), sv.shape[0]))
        for p, (i, j) in enumerate(pairs):
            a, b = slice(offsets[i], offsets[i + 1]), slice(offsets[j], offsets[j + 1])
            c[p, a], c[p, b] = coef[j - 1, a], coef[i, b]
        sign = -1.0 if k == 2 else 1.0  # scikit-learn's binary SVC: > 0 means classes_[1]
        self._sv, self._sv_sq = sv, (sv**2).sum(axis=1)
        self._coef_t = sign * c.T
        self._intercept = sign * np.asarray(svc.intercept_, dtype=np.float64)
        self._gamma = float(svc._gamma)  # the fitted γ ('scale' and 'auto' resolved)

    def __call__(self, Z: np.ndarray) -> np.ndarray:
        """(n, k(k−1)/2) pairwise decision values of the rows of ``Z`` (n, D)."""
        sq = (Z**2).sum(axis=1)[:, None] + self._sv_sq[None, :] - 2.0 * (Z @ self._sv.T)
        return np.exp(-self._gamma * np.maximum(sq, 0.0)) @ self._coef_t + self._intercept


class WindowClassifier:
    """Label and confidence of a fitted classifier, prepared once for many calls on single windows.

    Args:
        classifier: a fitted classifier of :func:`him.classify.make_classifier` (ADAG, DAG, OvO SVC,
            OvR, knn, FCM).

    Raises:
        InvalidInputError: a classifier of another type.
    """

    def __init__(self, classifier: Any) -> None:
        known = (
            ADAGClassifier,
            DAGClassifier,
            SVC,
            OneVsRestClassifier,
            KNeighborsClassifier,
            FuzzyCMeansClassifier,
            LinearDiscriminantAnalysis,
        )
        if not isinstance(classifier, known):
            raise InvalidInputError(
                f"no confidence is defined for a {type(classifier).__name__}; expected one of the "
                "classifiers of him.classify.make_classifier (ADAG, DAG, OvO SVC, OvR, knn, FCM, LDA)"
            )
        self.classifier = classifier
        svc = classifier if isinstance(classifier, SVC) else getattr(classifier, "svc_", None)
        fast = isinstance(svc, SVC) and svc.kernel == "rbf" and hasattr(svc, "_gamma")
        self._pairwise = RBFPairwise(svc) if fast else None

    def __call__(self, Z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(index, confidence)`` of the rows of ``Z`` (n, D), standardised features: (n,) positions of
        the predicted labels in ``classes_`` and (n,) confidences in [0, 1] (module docstring)."""
        clf = self.classifier
        if isinstance(clf, ADAGClassifier | DAGClassifier):
            d = clf.pairwise_decision_function(Z) if self._pairwise is None else self._pairwise(Z)
            idx = type(clf)._graph(d, clf.order_)
            return idx, _margin_confidence(d, idx)
        if isinstance(clf, SVC):
            d = self._pairwise(Z) if self._pairwise is not None else _svc_pairwise(clf, Z)
            idx = _libsvm_vote(d)
            return idx, _margin_confidence(d, idx)
        if isinstance(clf, OneVsRestClassifier):
            d = clf.decision_function(Z)
            if d.ndim == 1:  # two classes: one SVM, > 0 means classes_[1]
                d = np.column_stack([-d, d])
            idx = np.argmax(d, axis=1)
            rows = np.arange(d.shape[0])
            agree = (d < 0).sum(axis=1) - (d[rows, idx] < 0) + (d[rows, idx] > 0)
            return idx, agree / d.shape[1]
        if isinstance(clf, KNeighborsClassifier | LinearDiscriminantAnalysis):
            p = clf.predict_proba(Z)
            idx = np.argmax(p, axis=1)
            return idx, p[np.arange(p.shape[0]), idx]
        u = clf.membership(Z)  # FuzzyCMeansClassifier
        names = clf.cluster_labels_
        label = names[np.argmax(u, axis=1)]
        share = (u * (names[None, :] == label[:, None])).sum(axis=1)
        return np.searchsorted(clf.classes_, label), np.clip(share, 0.0, 1.0)


def classify_with_confidence(classifier: Any, Z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``WindowClassifier(classifier)(Z)``: class indices and confidences of the rows of ``Z``."""
    return WindowClassifier(classifier)(Z)


def _svc_pairwise(svc: SVC, Z: np.ndarray) -> np.ndarray:
    d = svc.decision_function(Z)
    return -d[:, None] if svc.classes_.size == 2 else d


def _libsvm_vote(d: np.ndarray) -> np.ndarray:
    """Class indices of libsvm's own max-wins voting (``SVC.predict``): a value > 0 votes for the lower
    class, 0 for the higher; the most votes win, ties to the lowest index."""
    k = n_classes_from_pairs(d.shape[1])
    pairs = np.array(pair_list(k), dtype=np.intp).reshape(-1, 2)
    votes = np.zeros((d.shape[0], k), dtype=np.intp)
    np.add.at(votes, (np.arange(d.shape[0])[:, None], np.where(d > 0, pairs[:, 0], pairs[:, 1])), 1)
    return np.argmax(votes, axis=1)

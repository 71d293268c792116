"""Factories for the classifiers the paper compares (§2.1, Table 1, §4): OvO, OvR, KNN, FCM, DAG, ADAG; and
the field's linear baseline, LDA.

- ``ovo``: :class:`~sklearn.svm.SVC` with ``decision_function_shape="ovo"``: k(k−1)/2 pairwise RBF SVMs and
  max-wins voting (Eq. 3–5), evaluated by libsvm.
- ``ovr``: :class:`~sklearn.multiclass.OneVsRestClassifier` of RBF SVCs: k binary SVMs, class of the largest
  decision value (Eq. 6–9).
- ``knn``: k-nearest neighbours, k = 5 as in the paper.
- ``fcm``: :class:`~him.classify.fcm.FuzzyCMeansClassifier` (10 clusters, 100 iterations, 1e-6), the
  unsupervised clustering, clusters named by optimal assignment.
- ``fcm_seeded``: the same with ``init="class_means"``: one cluster per class, seeded at the class mean
  and named by it (how the paper may have used FCM; :mod:`him.classify.fcm`).
- ``lda``: :class:`~sklearn.discriminant_analysis.LinearDiscriminantAnalysis` (SVD solver, no
  shrinkage), the usual first baseline of sEMG pattern recognition.
- ``dag`` / ``adag``: :class:`~him.classify.pairwise.DAGClassifier` / :class:`ADAGClassifier`.
"""

from __future__ import annotations

from typing import Any

from sklearn.base import ClassifierMixin
from sklearn.discriminant_analysis import LinearDiscriminantAnalysis
from sklearn.multiclass import OneVsRestClassifier
from sklearn.neighbors import KNeighborsClassifier
from sklearn.svm import SVC

from him._validation import format_choices
from him.classify.choices import CLASSIFIER_NAMES
from him.classify.fcm import FuzzyCMeansClassifier
from him.classify.pairwise import ADAGClassifier, DAGClassifier
from him.errors import InvalidInputError

__all__ = [
    "CLASSIFIER_NAMES",
    "make_classifier",
    "make_fcm_seeded",
    "make_knn",
    "make_lda",
    "make_ovo",
    "make_ovr",
]


def make_ovo(C: float = 1.0, gamma: float | str = "scale", **svc_params: Any) -> SVC:
    """One-versus-one RBF SVM with max-wins voting (Eq. 3–5); extra keywords go to :class:`SVC`."""
    return SVC(kernel="rbf", C=C, gamma=gamma, decision_function_shape="ovo", **svc_params)


def make_ovr(
    C: float = 1.0, gamma: float | str = "scale", n_jobs: int | None = None, **svc_params: Any
) -> OneVsRestClassifier:
    """One-versus-rest: k binary RBF SVMs, argmax of their decision values (Eq. 6–9)."""
    return OneVsRestClassifier(SVC(kernel="rbf", C=C, gamma=gamma, **svc_params), n_jobs=n_jobs)


def make_knn(k: int = 5, **knn_params: Any) -> KNeighborsClassifier:
    """k-nearest-neighbour classifier (the paper: k = 5)."""
    return KNeighborsClassifier(n_neighbors=k, **knn_params)


def make_lda(**lda_params: Any) -> LinearDiscriminantAnalysis:
    """Linear discriminant analysis (scikit-learn's defaults: SVD solver, no shrinkage)."""
    return LinearDiscriminantAnalysis(**lda_params)


def make_fcm_seeded(**fcm_params: Any) -> FuzzyCMeansClassifier:
    """Fuzzy C-means with one cluster per class seeded at its class mean (``init="class_means"``)."""
    return FuzzyCMeansClassifier(init="class_means", **fcm_params)


def make_classifier(name: str, **params: Any) -> ClassifierMixin:
    """A new, unfitted classifier by name (one of :data:`CLASSIFIER_NAMES`), keywords to its factory."""
    factories = {
        "adag": ADAGClassifier,
        "dag": DAGClassifier,
        "ovo": make_ovo,
        "ovr": make_ovr,
        "knn": make_knn,
        "fcm": FuzzyCMeansClassifier,
        "fcm_seeded": make_fcm_seeded,
        "lda": make_lda,
    }
    if name not in factories:
        raise InvalidInputError(
            f"unknown classifier {name!r}; expected one of: {format_choices(CLASSIFIER_NAMES)}"
        )
    return factories[name](**params)

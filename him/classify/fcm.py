"""Fuzzy C-means (Bezdek 1981) used as a classifier: the paper's FCM baseline (10 clusters, 100
iterations, 1e-6).

Two ways to start, the parameter ``init``:

* ``"random"`` (the default, the textbook algorithm): the clustering is unsupervised, labels are used
  only afterwards, to name the clusters. The initial centres are ``n_clusters`` distinct random samples.
  Each cluster gets a label by optimal assignment (Hungarian method,
  :func:`scipy.optimize.linear_sum_assignment`) on the cluster × class contingency weighted by
  memberships, ``W[c, l] = Σ_{i: y_i = l} u_ic``. With more clusters than classes, the clusters left over
  by the assignment take their majority (largest-weight) class; with fewer clusters than classes, some
  classes are never predicted.
* ``"class_means"`` (how the paper's 90.16 % may have been reached: its FCM has as many clusters as
  motions, 10): one centre per class, seeded at the mean of that class's training samples (the
  experiment gives standardised features), so the clusters are the classes and cluster ``c`` is named
  by the class it was seeded from — no assignment step; ``n_clusters`` is not used (``n_clusters_`` is
  the number of classes). The iterations are the same unsupervised FCM updates, so a centre may still
  drift towards another class's samples. Deterministic: ``random_state`` is not used.

High dimensions. With many features (the hybrid vector has hundreds) and ``m = 2`` the distances to all
centres are nearly equal, the memberships nearly uniform, and the updates pull every centre towards the
mean of all samples, whichever the start: the seeding then helps little. ``max_iter=1`` keeps the seeded
centres (a fuzzy nearest-class-mean classifier) and a fuzzifier nearer 1 (``m=1.2``) keeps the clusters
apart.

``predict`` returns the label of the cluster of highest membership.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from scipy.optimize import linear_sum_assignment
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.metrics.pairwise import euclidean_distances
from sklearn.utils.multiclass import check_classification_targets
from sklearn.utils.validation import check_is_fitted, validate_data

from him._validation import format_choices
from him.errors import InvalidInputError

__all__ = ["FCM_INITS", "FuzzyCMeansClassifier", "fcm_memberships"]

FCM_INITS: tuple[str, ...] = ("random", "class_means")
"""Valid ``init`` of :class:`FuzzyCMeansClassifier` (module docstring)."""


def fcm_memberships(sq_dist: np.ndarray, m: float) -> np.ndarray:
    """Fuzzy memberships (n_samples, n_clusters) from squared distances to the centres.

    ``u_ic = 1 / Σ_j (d_ic² / d_ij²)^(1/(m−1))``, computed as ratios to the row minimum so nothing
    overflows; a sample that sits exactly on one or more centres belongs to them in equal shares.
    """
    d2 = np.maximum(sq_dist, 0.0)
    dmin = d2.min(axis=1, keepdims=True)
    on_centre = dmin[:, 0] <= 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        w = (dmin / d2) ** (1.0 / (m - 1.0))
    u = w / w.sum(axis=1, keepdims=True)
    if on_centre.any():
        hits = (d2[on_centre] <= 0.0).astype(float)
        u[on_centre] = hits / hits.sum(axis=1, keepdims=True)
    return u


def _rng(random_state: int | np.random.Generator | np.random.RandomState | None) -> np.random.Generator:
    """A Generator of its own; never draws from numpy's global state."""
    if isinstance(random_state, np.random.RandomState):
        return np.random.default_rng(random_state.randint(np.iinfo(np.int32).max))
    return np.random.default_rng(random_state)


class FuzzyCMeansClassifier(ClassifierMixin, BaseEstimator):
    """Fuzzy C-means clustering of X, clusters named by optimal assignment to the training labels.

    Parameters
    ----------
    n_clusters : clusters c; the fit uses ``min(n_clusters, n_samples)`` (attribute ``n_clusters_``).
    m : fuzzifier, > 1 (2 is Bezdek's and MATLAB's default).
    max_iter : iteration limit (the paper: 100).
    tol : stop when the objective ``J = Σ u_ic^m ‖x_i − v_c‖²`` improves by less than ``tol`` between
        iterations (MATLAB ``fcm``'s "minimum improvement"; the paper: 1e-6).
    random_state : seed, Generator or RandomState; with ``init="random"`` the initial centres are ``c``
        distinct random samples. numpy's global random state is never used.
    init : ``"random"`` or ``"class_means"`` (:data:`FCM_INITS`, module docstring).

    Attributes
    ----------
    classes_, cluster_centers_ (c, n_features), cluster_labels_ (c,), n_clusters_, n_iter_, objective_,
    n_features_in_.
    """

    def __init__(
        self,
        n_clusters: int = 10,
        m: float = 2.0,
        max_iter: int = 100,
        tol: float = 1e-6,
        random_state: int | np.random.Generator | None = None,
        *,
        init: str = "random",
    ) -> None:
        self.n_clusters = n_clusters
        self.m = m
        self.max_iter = max_iter
        self.tol = tol
        self.random_state = random_state
        self.init = init

    def _check_params(self) -> None:
        if not (isinstance(self.n_clusters, int | np.integer) and self.n_clusters >= 1):
            raise InvalidInputError(f"n_clusters must be an integer >= 1, got {self.n_clusters!r}")
        if not (np.isfinite(self.m) and self.m > 1):
            raise InvalidInputError(f"m must be a finite number > 1, got {self.m!r}")
        if not (isinstance(self.max_iter, int | np.integer) and self.max_iter >= 1):
            raise InvalidInputError(f"max_iter must be an integer >= 1, got {self.max_iter!r}")
        if not (np.isfinite(self.tol) and self.tol >= 0):
            raise InvalidInputError(f"tol must be a finite number >= 0, got {self.tol!r}")
        if not isinstance(self.init, str) or self.init not in FCM_INITS:
            choices = format_choices(FCM_INITS)
            raise InvalidInputError(f"unknown init {self.init!r}; expected one of: {choices}")

    def fit(self, X: npt.ArrayLike, y: npt.ArrayLike) -> FuzzyCMeansClassifier:
        """Cluster X (n_samples, n_features), then name the clusters with the labels y (n_samples,)."""
        self._check_params()
        X, y = validate_data(self, X, y, dtype=np.float64)
        check_classification_targets(y)
        self.classes_, y_idx = np.unique(y, return_inverse=True)
        n = X.shape[0]
        seeded = self.init == "class_means"
        if seeded:
            c = self.classes_.size
            centres = np.zeros((c, X.shape[1]))
            np.add.at(centres, y_idx, X)
            centres /= np.bincount(y_idx, minlength=c)[:, None]
        else:
            c = min(int(self.n_clusters), n)
            centres = X[_rng(self.random_state).choice(n, size=c, replace=False)].copy()
        previous = np.inf
        for it in range(1, int(self.max_iter) + 1):
            d2 = euclidean_distances(X, centres, squared=True)
            u = fcm_memberships(d2, self.m)
            um = u**self.m
            objective = float(np.sum(um * d2))
            if abs(previous - objective) < self.tol or it == self.max_iter:
                break
            previous = objective
            centres = (um.T @ X) / np.maximum(um.sum(axis=0), np.finfo(float).tiny)[:, None]
        self.cluster_centers_ = centres
        self.n_clusters_ = c
        self.n_iter_ = it
        self.objective_ = objective
        if seeded:
            self.cluster_labels_ = self.classes_.copy()
            return self
        weight = np.zeros((c, self.classes_.size))
        np.add.at(weight.T, y_idx, u)
        rows, cols = linear_sum_assignment(weight, maximize=True)
        label_idx = np.argmax(weight, axis=1)
        label_idx[rows] = cols
        self.cluster_labels_ = self.classes_[label_idx]
        return self

    def membership(self, X: npt.ArrayLike) -> np.ndarray:
        """Fuzzy memberships (n_samples, n_clusters_) of X to the fitted clusters; rows sum to 1."""
        check_is_fitted(self)
        X = validate_data(self, X, reset=False, dtype=np.float64)
        return fcm_memberships(euclidean_distances(X, self.cluster_centers_, squared=True), self.m)

    def predict(self, X: npt.ArrayLike) -> np.ndarray:
        """The label (n_samples,) of the cluster with the highest membership."""
        check_is_fitted(self)
        return self.cluster_labels_[np.argmax(self.membership(X), axis=1)]

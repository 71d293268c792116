"""Node-order sensitivity of DAG and ADAG on one fitted set of pairwise SVMs.

The paper claims ADAG "reduces the dependence on the node order" (§2.3). Both graphs read the same
pairwise decision values, so the test is cheap: compute the (n_samples, k(k−1)/2) decision matrix once,
then evaluate both graphs under many random node orders and compare the spread of their accuracies.
OvO voting does not depend on order; its accuracy is given for reference.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import numpy.typing as npt
from sklearn.svm import SVC

from him.classify.graphs import adag_predict, dag_predict, ovo_vote
from him.classify.pairwise import ADAGClassifier, _PairwiseGraphClassifier
from him.errors import InvalidInputError

__all__ = ["OrderSensitivity", "OrderSummary", "order_sensitivity"]


class OrderSummary(NamedTuple):
    """Test accuracies of one graph over the random orders: per order (n_orders,) and their summary."""

    accuracies: np.ndarray
    mean: float
    std: float
    min: float
    max: float
    range: float

    @classmethod
    def of(cls, accuracies: np.ndarray) -> OrderSummary:
        a = np.asarray(accuracies, dtype=float)
        return cls(a, float(a.mean()), float(a.std()), float(a.min()), float(a.max()), float(np.ptp(a)))


class OrderSensitivity(NamedTuple):
    """``orders``: (n_orders, k) the node orders tried, as class labels; ``dag``, ``adag``: accuracy
    summaries; ``ovo_accuracy``: max-wins voting (Eq. 3–5, sign(0) = +1) on the same values."""

    orders: np.ndarray
    dag: OrderSummary
    adag: OrderSummary
    ovo_accuracy: float


def order_sensitivity(
    model: _PairwiseGraphClassifier | SVC,
    X_test: npt.ArrayLike,
    y_test: npt.ArrayLike,
    n_orders: int = 200,
    random_state: int | np.random.Generator | None = None,
) -> OrderSensitivity:
    """Accuracy of DAG and ADAG on (X_test, y_test) over ``n_orders`` random node orders.

    ``model``: a fitted :class:`ADAGClassifier` / :class:`DAGClassifier` (shared or per-pair SVMs) or a
    fitted RBF :class:`~sklearn.svm.SVC`. Orders are drawn uniformly (independent permutations, repeats
    possible) from ``np.random.default_rng(random_state)``.
    """
    if not (isinstance(n_orders, int | np.integer) and n_orders >= 1):
        raise InvalidInputError(f"n_orders must be an integer >= 1, got {n_orders!r}")
    est = model if isinstance(model, _PairwiseGraphClassifier) else ADAGClassifier.from_svc(model)
    d = est.pairwise_decision_function(X_test)
    y = np.asarray(y_test)
    if y.shape != (d.shape[0],):
        raise InvalidInputError(f"y_test must have shape ({d.shape[0]},) to match X_test; got {y.shape}")
    classes = est.classes_
    k = classes.size
    rng = np.random.default_rng(random_state)
    orders = np.array([rng.permutation(k) for _ in range(n_orders)])
    dag = np.array([np.mean(classes[dag_predict(d, o)] == y) for o in orders])
    adag = np.array([np.mean(classes[adag_predict(d, o)] == y) for o in orders])
    ovo = float(np.mean(classes[ovo_vote(d)] == y))
    return OrderSensitivity(classes[orders], OrderSummary.of(dag), OrderSummary.of(adag), ovo)

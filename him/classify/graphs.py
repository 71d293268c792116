"""Decision graphs over pairwise decision values: max-wins voting (OvO), DAG and ADAG.

All three multiclass schemes of the paper (§2.1–2.3) combine the same k(k−1)/2 binary classifiers and
differ only in which of them are asked, and in which order. The functions here take the pairwise
decision matrix ``D`` and return class *indices* (positions in the sorted ``classes_``); they are pure
and vectorised over samples (a Python loop runs over graph levels or steps, never over samples).

Layout of ``D`` — scikit-learn's ``SVC(decision_function_shape="ovo")`` layout: ``(n_samples,
k(k−1)/2)``, columns for the pairs (0, 1), (0, 2), …, (0, k−1), (1, 2), …, (k−2, k−1), and a value
``D[:, col(i, j)] >= 0`` is a vote for the lower index ``i``, a negative value for ``j``.

Ties: Eq. 4 of the paper defines sign(0) = +1, so a decision value of exactly 0 goes to the lower class
index. (libsvm's own voting inside ``SVC.predict`` gives an exact 0 to the higher index; exact zeros are
vanishingly rare with real data, but the convention here is the paper's.)

- :func:`ovo_vote`: Eq. 3–5, every pair votes, argmax of the votes (ties in the count go to the lowest
  index, as in libsvm).
- :func:`dag_predict`: Platt et al. (2000). The classes form a list in node order; the first is tested
  against the last, the loser leaves the list; k−1 evaluations.
- :func:`adag_predict`: Kijsirikul & Ussivakul (2002), the paper's Figure 3 "reversed triangle". The
  first level pairs the classes in node order (1st vs 2nd, 3rd vs 4th, …); winners are re-paired level by
  level in the same order; with an odd count the last class passes up unopposed, to the end of the next
  level. k−1 evaluations in ⌈log2 k⌉ levels.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from him.errors import InvalidInputError

__all__ = [
    "GraphTrace",
    "adag_predict",
    "adag_trace",
    "dag_predict",
    "dag_trace",
    "n_classes_from_pairs",
    "ovo_vote",
    "pair_index_table",
    "pair_list",
]


class GraphTrace(NamedTuple):
    """The nodes a decision graph evaluated for each sample, in evaluation order.

    ``prediction``: (n_samples,) winning class; ``pairs``: (n_samples, k−1, 2) the two classes compared
    at each evaluated node (node order, not sorted); ``winners``: (n_samples, k−1) the winner of each node.
    """

    prediction: np.ndarray
    pairs: np.ndarray
    winners: np.ndarray


def pair_list(n_classes: int) -> list[tuple[int, int]]:
    """The pairs ``(i, j)``, i < j, in the column order of ``D``: (0, 1), (0, 2), …, (k−2, k−1)."""
    return [(i, j) for i in range(n_classes) for j in range(i + 1, n_classes)]


def pair_index_table(n_classes: int) -> np.ndarray:
    """(k, k) int table: ``table[i, j] == table[j, i]`` is the column of pair {i, j} in ``D``.

    The diagonal holds −1."""
    table = np.full((n_classes, n_classes), -1, dtype=np.intp)
    for col, (i, j) in enumerate(pair_list(n_classes)):
        table[i, j] = table[j, i] = col
    return table


def n_classes_from_pairs(n_pairs: int) -> int:
    """k such that k(k−1)/2 == ``n_pairs``; raise if there is none."""
    k = round(float((1 + np.sqrt(1 + 8 * n_pairs)) / 2))
    if n_pairs < 1 or k * (k - 1) // 2 != n_pairs:
        raise InvalidInputError(
            f"{n_pairs} pairwise columns is not k(k-1)/2 for any number of classes k >= 2"
        )
    return k


def _check_inputs(decision: npt.ArrayLike, order: npt.ArrayLike | None) -> tuple[np.ndarray, np.ndarray]:
    d = np.asarray(decision, dtype=float)
    if d.ndim != 2:
        raise InvalidInputError(f"decision values must be 2-D (n_samples, n_pairs), got shape {d.shape}")
    k = n_classes_from_pairs(d.shape[1])
    if order is None:
        return d, np.arange(k)
    o = np.asarray(order)
    if o.shape != (k,) or o.dtype.kind not in "iu" or not np.array_equal(np.sort(o), np.arange(k)):
        raise InvalidInputError(
            f"order must be a permutation of the class indices 0..{k - 1} (decision values have "
            f"{d.shape[1]} pairwise columns, so k = {k}); got {o.tolist()}"
        )
    return d, o.astype(np.intp)


def _node(d: np.ndarray, table: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Winners of the nodes (a, b): ``a`` and ``b`` are (n_samples, m) class indices."""
    values = np.take_along_axis(d, table[a, b], axis=1)
    return np.where(values >= 0, np.minimum(a, b), np.maximum(a, b))


def ovo_vote(decision: npt.ArrayLike) -> np.ndarray:
    """Max-wins voting (Eq. 3–5) over all pairs; returns (n_samples,) class indices."""
    d, _ = _check_inputs(decision, None)
    k = n_classes_from_pairs(d.shape[1])
    pairs = np.array(pair_list(k))
    winners = np.where(d >= 0, pairs[:, 0], pairs[:, 1])
    votes = np.zeros((d.shape[0], k), dtype=np.intp)
    np.add.at(votes, (np.arange(d.shape[0])[:, None], winners), 1)
    return np.argmax(votes, axis=1)


def _dag(d: np.ndarray, order: np.ndarray, record: list | None) -> np.ndarray:
    n, k = d.shape[0], order.size
    table = pair_index_table(k)
    left = np.zeros(n, dtype=np.intp)
    right = np.full(n, k - 1, dtype=np.intp)
    for _ in range(k - 1):
        a, b = order[left], order[right]
        w = _node(d, table, a[:, None], b[:, None])[:, 0]
        if record is not None:
            record.append((a, b, w))
        first_won = w == a
        right = np.where(first_won, right - 1, right)
        left = np.where(first_won, left, left + 1)
    return order[left]


def _adag(d: np.ndarray, order: np.ndarray, record: list | None) -> np.ndarray:
    n, k = d.shape[0], order.size
    table = pair_index_table(k)
    alive = np.broadcast_to(order, (n, k))
    while alive.shape[1] > 1:
        m = alive.shape[1]
        a, b = alive[:, 0 : m - 1 : 2], alive[:, 1:m:2]
        w = _node(d, table, a, b)
        if record is not None:
            record.extend((a[:, c], b[:, c], w[:, c]) for c in range(w.shape[1]))
        alive = np.concatenate([w, alive[:, m - 1 :]], axis=1) if m % 2 else w
    return alive[:, 0].copy()


def _trace(run, decision: npt.ArrayLike, order: npt.ArrayLike | None) -> GraphTrace:
    d, o = _check_inputs(decision, order)
    record: list = []
    prediction = run(d, o, record)
    pairs = np.stack([np.stack([a, b], axis=1) for a, b, _ in record], axis=1)
    winners = np.stack([w for _, _, w in record], axis=1)
    return GraphTrace(prediction, pairs, winners)


def dag_predict(decision: npt.ArrayLike, order: npt.ArrayLike | None = None) -> np.ndarray:
    """DAG (list elimination) over ``decision`` (n_samples, k(k−1)/2); ``order``: node order of the k
    class indices (None: 0..k−1). Returns (n_samples,) class indices."""
    d, o = _check_inputs(decision, order)
    return _dag(d, o, None)


def adag_predict(decision: npt.ArrayLike, order: npt.ArrayLike | None = None) -> np.ndarray:
    """ADAG (reversed triangle, pairs re-paired level by level) over ``decision`` (n_samples,
    k(k−1)/2); ``order``: node order of the class indices (None: 0..k−1). Returns (n_samples,) indices."""
    d, o = _check_inputs(decision, order)
    return _adag(d, o, None)


def dag_trace(decision: npt.ArrayLike, order: npt.ArrayLike | None = None) -> GraphTrace:
    """:func:`dag_predict` with the evaluated nodes of every sample (k−1 of them)."""
    return _trace(_dag, decision, order)


def adag_trace(decision: npt.ArrayLike, order: npt.ArrayLike | None = None) -> GraphTrace:
    """:func:`adag_predict` with the evaluated nodes of every sample, level by level (k−1 of them)."""
    return _trace(_adag, decision, order)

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
- :func:`dag_predict_lazy`, :func:`adag_predict_lazy`: the same graphs when each pair's decision values
  come from a function asked only for the nodes a sample reaches (k−1 per sample, not k(k−1)/2), as
  with one binary SVM per pair.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from him.errors import InvalidInputError

__all__ = [
    "GraphTrace",
    "PairDecision",
    "adag_predict",
    "adag_predict_lazy",
    "adag_trace",
    "dag_predict",
    "dag_predict_lazy",
    "dag_trace",
    "n_classes_from_pairs",
    "ovo_vote",
    "pair_index_table",
    "pair_list",
]

PairDecision = Callable[[int, np.ndarray], np.ndarray]
"""``f(col, rows)``: the decision values (len(rows),) of pair column ``col`` for the samples ``rows``."""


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


@functools.lru_cache(maxsize=32)
def _table(n_classes: int) -> np.ndarray:
    """:func:`pair_index_table`, built once per class count (read-only)."""
    table = pair_index_table(n_classes)
    table.flags.writeable = False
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


Fill = Callable[[np.ndarray, np.ndarray], None]


def _node(d: np.ndarray, table: np.ndarray, a: np.ndarray, b: np.ndarray, fill: Fill | None) -> np.ndarray:
    """Winners of the nodes (a, b): ``a`` and ``b`` are (n_samples, m) class indices; ``fill(d, cols)``,
    if given, first computes the entries of ``d`` the nodes read."""
    cols = table[a, b]
    if fill is not None:
        fill(d, cols)
    values = np.take_along_axis(d, cols, axis=1)
    return np.where(values >= 0, np.minimum(a, b), np.maximum(a, b))


def _filler(pair_decision: PairDecision) -> Fill:
    """A ``fill`` for :func:`_node` that asks ``pair_decision`` for the entries still NaN, one call per
    pair column, for the samples that reach it."""

    def fill(d: np.ndarray, cols: np.ndarray) -> None:
        rows, c = np.nonzero(np.isnan(np.take_along_axis(d, cols, axis=1)))
        needed = cols[rows, c]
        for col in np.unique(needed):
            r = np.unique(rows[needed == col])
            d[r, col] = pair_decision(int(col), r)

    return fill


def ovo_vote(decision: npt.ArrayLike) -> np.ndarray:
    """Max-wins voting (Eq. 3–5) over all pairs; returns (n_samples,) class indices."""
    d, _ = _check_inputs(decision, None)
    k = n_classes_from_pairs(d.shape[1])
    pairs = np.array(pair_list(k))
    winners = np.where(d >= 0, pairs[:, 0], pairs[:, 1])
    votes = np.zeros((d.shape[0], k), dtype=np.intp)
    np.add.at(votes, (np.arange(d.shape[0])[:, None], winners), 1)
    return np.argmax(votes, axis=1)


def _winner(row: np.ndarray, table: np.ndarray, a: int, b: int) -> int:
    """The winner of node (a, b) for one sample's decision values, as :func:`_node`."""
    return min(a, b) if row[table[a, b]] >= 0 else max(a, b)


def _dag(d: np.ndarray, order: np.ndarray, record: list | None, fill: Fill | None = None) -> np.ndarray:
    n, k = d.shape[0], order.size
    table = _table(k)
    if n == 1 and record is None and fill is None:  # one sample (a stream's window): plain integers
        row, nodes, left, right = d[0], order.tolist(), 0, k - 1
        for _ in range(k - 1):
            if _winner(row, table, nodes[left], nodes[right]) == nodes[left]:
                right -= 1
            else:
                left += 1
        return order[left : left + 1].copy()
    left = np.zeros(n, dtype=np.intp)
    right = np.full(n, k - 1, dtype=np.intp)
    for _ in range(k - 1):
        a, b = order[left], order[right]
        w = _node(d, table, a[:, None], b[:, None], fill)[:, 0]
        if record is not None:
            record.append((a, b, w))
        first_won = w == a
        right = np.where(first_won, right - 1, right)
        left = np.where(first_won, left, left + 1)
    return order[left]


def _adag(d: np.ndarray, order: np.ndarray, record: list | None, fill: Fill | None = None) -> np.ndarray:
    n, k = d.shape[0], order.size
    table = _table(k)
    if n == 1 and record is None and fill is None:
        row, nodes = d[0], order.tolist()
        while len(nodes) > 1:
            m = len(nodes)
            w = [_winner(row, table, nodes[c], nodes[c + 1]) for c in range(0, m - 1, 2)]
            nodes = w + nodes[m - 1 :] if m % 2 else w
        return np.array(nodes, dtype=order.dtype)
    alive = np.broadcast_to(order, (n, k))
    while alive.shape[1] > 1:
        m = alive.shape[1]
        a, b = alive[:, 0 : m - 1 : 2], alive[:, 1:m:2]
        w = _node(d, table, a, b, fill)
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


def _lazy(run, pair_decision: PairDecision, n_samples: int, n_classes: int, order: npt.ArrayLike | None):
    n_pairs = n_classes * (n_classes - 1) // 2
    if isinstance(n_samples, bool) or not isinstance(n_samples, int | np.integer) or n_samples < 0:
        raise InvalidInputError(f"n_samples must be an integer >= 0, got {n_samples!r}")
    d = np.full((int(n_samples), n_pairs), np.nan)
    _, o = _check_inputs(d, order)  # checks n_classes (through n_pairs) and order
    return run(d, o, None, _filler(pair_decision))


def dag_predict_lazy(
    pair_decision: PairDecision, n_samples: int, n_classes: int, order: npt.ArrayLike | None = None
) -> np.ndarray:
    """:func:`dag_predict` with the decision values of pair column ``col`` (layout of ``D``) given by
    ``pair_decision(col, rows)`` for the samples ``rows`` that reach one of its nodes; each column is
    asked once. Returns (n_samples,) class indices, those of :func:`dag_predict` on the full ``D``."""
    return _lazy(_dag, pair_decision, n_samples, n_classes, order)


def adag_predict_lazy(
    pair_decision: PairDecision, n_samples: int, n_classes: int, order: npt.ArrayLike | None = None
) -> np.ndarray:
    """:func:`adag_predict` with pair decision values asked for only where needed, as
    :func:`dag_predict_lazy`. Returns (n_samples,) class indices."""
    return _lazy(_adag, pair_decision, n_samples, n_classes, order)

"""Decision graphs on hand-built pairwise decision matrices."""

from __future__ import annotations

import numpy as np
import pytest

from him.classify.graphs import (
    adag_predict,
    adag_predict_lazy,
    adag_trace,
    dag_predict,
    dag_predict_lazy,
    dag_trace,
    n_classes_from_pairs,
    ovo_vote,
    pair_index_table,
    pair_list,
)
from him.errors import InvalidInputError

# k = 4, columns (0,1) (0,2) (0,3) (1,2) (1,3) (2,3); >= 0 is a vote for the lower index.
ROW_A = [+1.0, -1.0, +1.0, +1.0, -1.0, +1.0]  # 0>1, 2>0, 0>3, 1>2, 3>1, 2>3
ROW_TIE = [0.0, -1.0, -1.0, -1.0, -1.0, 0.0]  # 0=1 (→0), 2>0, 3>0, 2>1, 3>1, 2=3 (→2)


def test_pair_layout_matches_sklearn_ovo_order() -> None:
    assert pair_list(4) == [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)]
    t = pair_index_table(4)
    assert t[0, 1] == t[1, 0] == 0
    assert t[1, 3] == t[3, 1] == 4
    assert t[2, 3] == 5
    assert np.all(np.diag(t) == -1)
    assert n_classes_from_pairs(1) == 2
    assert n_classes_from_pairs(45) == 10


def test_dag_and_adag_on_hand_built_row() -> None:
    d = np.array([ROW_A])
    # DAG [0,1,2,3]: 0v3 → 0 (3 leaves); 0v2 → 2 (0 leaves); 1v2 → 1.
    tr = dag_trace(d)
    assert dag_predict(d).tolist() == [1]
    assert tr.pairs[0].tolist() == [[0, 3], [0, 2], [1, 2]]
    assert tr.winners[0].tolist() == [0, 2, 1]
    # ADAG [0,1,2,3]: 0v1 → 0, 2v3 → 2; then 0v2 → 2.
    ta = adag_trace(d)
    assert adag_predict(d).tolist() == [2]
    assert ta.pairs[0].tolist() == [[0, 1], [2, 3], [0, 2]]
    assert ta.winners[0].tolist() == [0, 2, 2]
    # Votes: 0 and 2 have two each; the lower index wins the count tie.
    assert ovo_vote(d).tolist() == [0]


def test_node_order_changes_the_paths() -> None:
    d = np.array([ROW_A])
    order = [3, 1, 0, 2]
    # DAG: 3v2 → 2 (3 leaves); 1v2 → 1 (2 leaves); 1v0 → 0.
    assert dag_trace(d, order).pairs[0].tolist() == [[3, 2], [1, 2], [1, 0]]
    assert dag_predict(d, order).tolist() == [0]
    # ADAG: 3v1 → 3, 0v2 → 2; 3v2 → 2.
    assert adag_trace(d, order).pairs[0].tolist() == [[3, 1], [0, 2], [3, 2]]
    assert adag_predict(d, order).tolist() == [2]


def test_zero_decision_goes_to_lower_index() -> None:
    d = np.array([ROW_TIE])
    # DAG: 0v3 → 3; 1v3 → 3; 2v3 is 0 → 2. With sign(0) = −1 it would be 3.
    assert dag_trace(d).winners[0].tolist() == [3, 3, 2]
    # ADAG: 0v1 is 0 → 0; 2v3 is 0 → 2; 0v2 → 2.
    assert adag_trace(d).winners[0].tolist() == [0, 2, 2]
    binary = np.array([[0.5], [-0.5], [0.0]])
    for f in (dag_predict, adag_predict, ovo_vote):
        assert f(binary).tolist() == [0, 1, 0]


def test_unpaired_class_passes_up_for_k3() -> None:
    # (0,1) (0,2) (1,2): 1>0, 0>2, 2>1. ADAG [0,1,2]: 0v1 → 1, 2 passes up; 1v2 → 2.
    d = np.array([[-1.0, 1.0, -1.0]])
    t = adag_trace(d)
    assert t.pairs[0].tolist() == [[0, 1], [1, 2]]
    assert t.prediction.tolist() == [2]
    # The same with the order reversed: 2v1 → 2, 0 passes up; 2v0 → 0.
    assert adag_trace(d, [2, 1, 0]).pairs[0].tolist() == [[2, 1], [2, 0]]
    assert adag_predict(d, [2, 1, 0]).tolist() == [0]


def test_k5_last_class_enters_only_at_the_last_level() -> None:
    rng = np.random.default_rng(1)
    d = rng.standard_normal((50, 10))
    t = adag_trace(d)
    assert t.pairs.shape == (50, 4, 2)
    assert np.all(t.pairs[:, :3] != 4)  # levels 1 and 2: class 4 unpaired
    assert np.all(t.pairs[:, 0] == [0, 1]) and np.all(t.pairs[:, 1] == [2, 3])  # level 1
    assert np.array_equal(t.pairs[:, 2], t.winners[:, :2])  # level 2: the two winners
    assert np.array_equal(t.pairs[:, 3], np.stack([t.winners[:, 2], np.full(50, 4)], axis=1))  # level 3


def _reference_dag(row: np.ndarray, order: list[int]) -> int:
    table = pair_index_table(len(order))
    alive = list(order)
    while len(alive) > 1:
        a, b = alive[0], alive[-1]
        w = min(a, b) if row[table[a, b]] >= 0 else max(a, b)
        alive.remove(b if w == a else a)
    return alive[0]


def _reference_adag(row: np.ndarray, order: list[int]) -> int:
    table = pair_index_table(len(order))
    alive = list(order)
    while len(alive) > 1:
        nxt = []
        for p in range(0, len(alive) - 1, 2):
            a, b = alive[p], alive[p + 1]
            nxt.append(min(a, b) if row[table[a, b]] >= 0 else max(a, b))
        if len(alive) % 2:
            nxt.append(alive[-1])
        alive = nxt
    return alive[0]


@pytest.mark.parametrize("k", [2, 3, 6, 7])
def test_vectorised_graphs_match_per_sample_reference(k: int) -> None:
    rng = np.random.default_rng(k)
    d = rng.standard_normal((40, k * (k - 1) // 2))
    d[rng.random(d.shape) < 0.1] = 0.0
    for _ in range(3):
        order = rng.permutation(k).tolist()
        assert dag_predict(d, order).tolist() == [_reference_dag(r, order) for r in d]
        assert adag_predict(d, order).tolist() == [_reference_adag(r, order) for r in d]
        for tr in (dag_trace(d, order), adag_trace(d, order)):
            assert tr.pairs.shape == (40, k - 1, 2)  # k − 1 evaluations
            assert np.all((tr.winners == tr.pairs[..., 0]) | (tr.winners == tr.pairs[..., 1]))
            assert np.array_equal(tr.winners[:, -1], tr.prediction)


def test_ovo_vote_counts() -> None:
    # k = 3: 0>1, 0>2, 1>2 → votes 2, 1, 0; and 1>0, 2>0, 2>1 → votes 0, 1, 2.
    d = np.array([[1.0, 1.0, 1.0], [-1.0, -1.0, -1.0]])
    assert ovo_vote(d).tolist() == [0, 2]


def test_errors_name_the_shapes() -> None:
    with pytest.raises(InvalidInputError, match=r"must be 2-D .* got shape \(6,\)"):
        dag_predict(np.zeros(6))
    with pytest.raises(InvalidInputError, match=r"5 pairwise columns is not k\(k-1\)/2"):
        adag_predict(np.zeros((2, 5)))
    with pytest.raises(
        InvalidInputError, match=r"permutation of the class indices 0..3 .* got \[0, 1, 1, 2\]"
    ):
        adag_predict(np.zeros((2, 6)), [0, 1, 1, 2])
    with pytest.raises(InvalidInputError, match=r"permutation of the class indices 0..2"):
        dag_predict(np.zeros((2, 3)), [0, 1, 2, 3])


@pytest.mark.parametrize("k", [2, 3, 4, 7, 10])
@pytest.mark.parametrize("graph", ["dag", "adag"])
def test_lazy_graphs_ask_each_column_once_and_give_the_full_graphs_labels(k: int, graph: str) -> None:
    rng = np.random.default_rng(k)
    d = rng.normal(size=(50, k * (k - 1) // 2))
    d[rng.random(d.shape) < 0.05] = 0.0  # ties go to the lower class in both
    order = rng.permutation(k)
    full, lazy = (dag_predict, dag_predict_lazy) if graph == "dag" else (adag_predict, adag_predict_lazy)
    asked: list[tuple[int, np.ndarray]] = []

    def pair_decision(col: int, rows: np.ndarray) -> np.ndarray:
        asked.append((col, rows.copy()))
        return d[rows, col]

    assert np.array_equal(lazy(pair_decision, 50, k, order), full(d, order))
    cols = [c for c, _ in asked]
    assert len(cols) == len(set(cols))  # every column asked once, for all the rows that reach it
    assert sum(r.size for _, r in asked) == 50 * (k - 1)  # k−1 nodes per sample, not k(k−1)/2
    one: list[int] = []
    lazy(lambda c, r: (one.append(c), d[3 + r, c])[1], 1, k, order)
    assert len(one) == k - 1


def test_lazy_graphs_check_their_arguments() -> None:
    with pytest.raises(InvalidInputError, match="n_samples must be an integer >= 0"):
        adag_predict_lazy(lambda c, r: np.zeros(r.size), -1, 3)
    with pytest.raises(InvalidInputError, match="order"):
        dag_predict_lazy(lambda c, r: np.zeros(r.size), 2, 3, order=[0, 1])
    assert adag_predict_lazy(lambda c, r: np.zeros(r.size), 0, 3).shape == (0,)


@pytest.mark.parametrize("k", [2, 3, 5, 8, 11])
def test_one_sample_takes_the_same_path_as_a_batch(k: int) -> None:
    rng = np.random.default_rng(100 + k)
    d = rng.normal(size=(40, k * (k - 1) // 2))
    d[rng.random(d.shape) < 0.1] = 0.0
    for order in (None, rng.permutation(k)):
        for graph in (dag_predict, adag_predict):
            batch = graph(d, order)
            assert [graph(d[i : i + 1], order)[0] for i in range(40)] == batch.tolist()

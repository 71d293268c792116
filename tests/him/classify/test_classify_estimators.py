"""ADAG/DAG/FCM estimators, the baselines and the order-sensitivity analysis."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.base import clone
from sklearn.datasets import make_blobs
from sklearn.discriminant_analysis import LinearDiscriminantAnalysis
from sklearn.exceptions import NotFittedError
from sklearn.model_selection import cross_val_score
from sklearn.multiclass import OneVsRestClassifier
from sklearn.neighbors import KNeighborsClassifier
from sklearn.svm import SVC
from sklearn.utils.estimator_checks import parametrize_with_checks

import him.classify
from him.classify import (
    CLASSIFIER_NAMES,
    ADAGClassifier,
    DAGClassifier,
    FuzzyCMeansClassifier,
    adag_predict,
    dag_predict,
    fcm_memberships,
    make_classifier,
    order_sensitivity,
    ovo_vote,
)
from him.errors import InvalidInputError


@parametrize_with_checks(
    [ADAGClassifier(), DAGClassifier(), FuzzyCMeansClassifier(), FuzzyCMeansClassifier(init="class_means")]
)
def test_sklearn_estimator_contract(estimator, check) -> None:
    check(estimator)


def test_all_names_resolve() -> None:
    for name in him.classify.__all__:
        assert getattr(him.classify, name) is not None


def _blobs(k: int, std: float, n: int = 40 * 4, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    centres = np.array([[0, 0], [10, 0], [0, 10], [10, 10], [5, 20]])[:k]
    return make_blobs(n_samples=n, centers=centres, cluster_std=std, random_state=seed)


def test_sklearn_ovo_sign_convention_positive_votes_for_lower_class() -> None:
    X, y = _blobs(3, 0.5, n=90)
    svc = SVC(decision_function_shape="ovo").fit(X, y)
    d = svc.decision_function(X)
    assert d.shape == (90, 3)  # columns (0,1), (0,2), (1,2)
    assert np.all(d[y == 0, 0] > 0) and np.all(d[y == 0, 1] > 0)
    assert np.all(d[y == 1, 0] < 0) and np.all(d[y == 1, 2] > 0)
    assert np.all(d[y == 2, 1] < 0) and np.all(d[y == 2, 2] < 0)
    # The same convention reproduces libsvm's own vote on overlapping data, where votes differ.
    Xo, yo = _blobs(4, 4.0, n=200)
    svo = SVC(decision_function_shape="ovo").fit(Xo, yo)
    assert np.array_equal(ovo_vote(svo.decision_function(Xo)), svo.predict(Xo))


def test_separable_data_dag_adag_ovo_agree_for_any_order() -> None:
    X, y = _blobs(4, 0.5)
    svc = SVC(decision_function_shape="ovo").fit(X, y)
    assert np.array_equal(svc.predict(X), y)
    for order in (None, [3, 1, 0, 2], [2, 3, 1, 0]):
        assert np.array_equal(ADAGClassifier(order=order).fit(X, y).predict(X), y)
        assert np.array_equal(DAGClassifier.from_svc(svc, order=order).predict(X), y)


def test_binary_problem_has_one_pair() -> None:
    X, y = _blobs(2, 2.0, n=80)
    svc = SVC().fit(X, y)
    for cls in (ADAGClassifier, DAGClassifier):
        est = cls().fit(X, y)
        d = est.pairwise_decision_function(X)
        assert d.shape == (80, 1)
        assert np.array_equal(np.where(d[:, 0] >= 0, 0, 1), svc.predict(X))
        assert np.array_equal(est.predict(X), svc.predict(X))
        assert est.n_evaluations_ == 1


def test_fit_matches_from_svc_and_leaves_the_svc_alone() -> None:
    X, y = _blobs(5, 3.0, n=150)
    svc = SVC(C=2.0, gamma=0.1).fit(X, y)  # default "ovr" shape
    wrapped = ADAGClassifier.from_svc(svc, order=[4, 0, 3, 1, 2])
    fitted = ADAGClassifier(C=2.0, gamma=0.1, order=[4, 0, 3, 1, 2]).fit(X, y)
    assert np.array_equal(wrapped.predict(X), fitted.predict(X))
    assert svc.decision_function_shape == "ovr"
    assert svc.decision_function(X).shape == (150, 5)
    assert wrapped.get_params()["C"] == 2.0 and wrapped.order_.tolist() == [4, 0, 3, 1, 2]
    assert cross_val_score(clone(wrapped), X, y, cv=3).mean() > 0.5  # clone is an unfitted twin


def test_from_svc_errors() -> None:
    X, y = _blobs(3, 1.0, n=60)
    with pytest.raises(
        InvalidInputError, match=r"needs a fitted sklearn\.svm\.SVC; got KNeighborsClassifier"
    ):
        ADAGClassifier.from_svc(KNeighborsClassifier().fit(X, y))
    with pytest.raises(NotFittedError):
        DAGClassifier.from_svc(SVC())
    with pytest.raises(InvalidInputError, match="needs an RBF SVC; got kernel='linear'"):
        ADAGClassifier.from_svc(SVC(kernel="linear").fit(X, y))


def test_order_validation_lists_the_classes() -> None:
    X, y = _blobs(3, 1.0, n=60)
    labels = np.array(["a", "b", "c"])[y]
    with pytest.raises(InvalidInputError, match=r"permutation of the 3 classes \(0, 1, 2\); got \[0, 1, 1\]"):
        ADAGClassifier(order=[0, 1, 1]).fit(X, y)
    with pytest.raises(
        InvalidInputError, match=r"permutation of the 3 classes \(a, b, c\); got \['a', 'b'\]"
    ):
        DAGClassifier(order=["a", "b"]).fit(X, labels)
    with pytest.raises(InvalidInputError, match=r"classes \(a, b, c\); got \['a', 'b', 'z'\]"):
        DAGClassifier(order=["a", "b", "z"]).fit(X, labels)
    est = DAGClassifier(order=["c", "a", "b"]).fit(X, labels)
    assert est.order_.tolist() == [2, 0, 1]


def test_decision_path_in_labels() -> None:
    X, y = _blobs(5, 0.5, n=100)
    labels = np.array(list("vwxyz"))[y]
    est = ADAGClassifier(order=list("zyxwv")).fit(X, labels)
    path = est.decision_path(X[:3])
    assert path.pairs.shape == (3, 4, 2) and est.n_evaluations_ == 4
    assert path.pairs[0, :2].tolist() == [["z", "y"], ["x", "w"]]  # level 1 in node order, v passes up
    assert np.array_equal(path.prediction, labels[:3])


def test_feature_count_mismatch_names_both_counts() -> None:
    X, y = make_blobs(n_samples=40, n_features=4, centers=3, random_state=0)
    est = ADAGClassifier().fit(X, y)
    with pytest.raises(ValueError, match="X has 3 features, but ADAGClassifier is expecting 4 features"):
        est.predict(X[:, :3])


def test_pair_params_equal_to_shared_reproduce_the_shared_svc() -> None:
    X, y = _blobs(4, 3.0)
    shared = ADAGClassifier(C=1.0, gamma=0.2).fit(X, y)
    params = {(a, b): (1.0, 0.2) for a in range(4) for b in range(a + 1, 4)}
    params[(3, 2)] = params.pop((2, 3))  # either orientation of a key
    per_pair = ADAGClassifier(pair_params=params).fit(X, y)
    assert per_pair.svc_ is None and len(per_pair.pair_estimators_) == 6
    np.testing.assert_allclose(
        per_pair.pairwise_decision_function(X), shared.pairwise_decision_function(X), atol=1e-3
    )
    assert np.array_equal(per_pair.predict(X), shared.predict(X))


@pytest.mark.parametrize("cls", [ADAGClassifier, DAGClassifier])
def test_per_pair_prediction_asks_only_the_paths_svcs_and_matches_the_full_graph(cls: type) -> None:
    X, y = _blobs(5, 1.0)
    rng = np.random.default_rng(0)
    params = {
        (a, b): (float(rng.uniform(0.5, 5)), float(rng.uniform(0.05, 1)))
        for a in range(5)
        for b in range(a + 1, 5)
    }
    est = cls(pair_params=params).fit(X, y)
    graph = adag_predict if cls is ADAGClassifier else dag_predict
    want = est.classes_[graph(est.pairwise_decision_function(X), est.order_)]
    assert np.array_equal(est.predict(X), want)
    assert np.array_equal(est.predict_validated(np.ascontiguousarray(X, dtype=np.float64)), want)
    shared = cls(C=2.0, gamma=0.3).fit(X, y)
    assert np.array_equal(shared.predict_validated(X.astype(np.float64)), shared.predict(X))


def test_pair_params_must_cover_every_pair() -> None:
    X, y = _blobs(3, 1.0, n=60)
    with pytest.raises(InvalidInputError, match=r"each of the 3 pairs .* missing \[\(1, 2\)\]"):
        DAGClassifier(pair_params={(0, 1): (1, 0.1), (0, 2): (1, 0.1)}).fit(X, y)
    with pytest.raises(InvalidInputError, match=r"unknown \[\(0, 7\)\]"):
        DAGClassifier(pair_params={(0, 1): (1, 0.1), (0, 2): (1, 0.1), (1, 2): (1, 1), (0, 7): (1, 1)}).fit(
            X, y
        )


def test_one_class_is_rejected() -> None:
    with pytest.raises(InvalidInputError, match="needs at least 2 classes; got 1 class"):
        ADAGClassifier().fit(np.zeros((5, 2)), np.ones(5))


def test_fcm_memberships_by_hand() -> None:
    # d² = 1 and 4, m = 2: u ∝ 1/1, 1/4 → 0.8, 0.2. A sample on two centres is shared equally.
    u = fcm_memberships(np.array([[1.0, 4.0], [0.0, 9.0]]), 2.0)
    np.testing.assert_allclose(u, [[0.8, 0.2], [1.0, 0.0]])
    np.testing.assert_allclose(fcm_memberships(np.array([[0.0, 4.0, 0.0]]), 2.0), [[0.5, 0.0, 0.5]])
    # m = 3: exponent 1/(m−1) = 1/2 → ∝ 1, 1/2 → 2/3, 1/3.
    np.testing.assert_allclose(fcm_memberships(np.array([[1.0, 4.0]]), 3.0), [[2 / 3, 1 / 3]])


@pytest.mark.parametrize("n_clusters", [4, 10])
def test_fcm_recovers_separated_blobs(n_clusters: int) -> None:
    X, y = _blobs(4, 1.0, n=200, seed=1)
    labels = np.array(["d", "c", "b", "a"])[y]  # label order unrelated to cluster order
    est = FuzzyCMeansClassifier(n_clusters=n_clusters, random_state=0).fit(X, labels)
    assert est.score(X, labels) > 0.95
    assert est.n_clusters_ == n_clusters and set(est.cluster_labels_) == {"a", "b", "c", "d"}
    np.testing.assert_allclose(est.membership(X[:5]).sum(axis=1), 1.0)


def test_fcm_is_deterministic_and_leaves_global_random_state() -> None:
    X, y = _blobs(3, 2.0, n=90)
    before = np.random.get_state()  # noqa: NPY002 (the legacy global state is what is checked)
    a = FuzzyCMeansClassifier(random_state=7).fit(X, y)
    b = FuzzyCMeansClassifier(random_state=7).fit(X, y)
    FuzzyCMeansClassifier(random_state=None).fit(X, y)
    after = np.random.get_state()  # noqa: NPY002
    assert before[0] == after[0] and np.array_equal(before[1], after[1]) and before[2:] == after[2:]
    np.testing.assert_array_equal(a.cluster_centers_, b.cluster_centers_)
    assert a.n_iter_ == b.n_iter_ and 1 <= a.n_iter_ <= 100


def test_fcm_few_samples_and_bad_params() -> None:
    est = FuzzyCMeansClassifier(n_clusters=10, random_state=0).fit([[0.0], [1.0], [10.0]], [0, 0, 1])
    assert est.n_clusters_ == 3 and est.predict([[0.2], [9.0]]).tolist() == [0, 1]
    with pytest.raises(InvalidInputError, match=r"m must be a finite number > 1, got 1\.0"):
        FuzzyCMeansClassifier(m=1.0).fit([[0.0], [1.0]], [0, 1])
    with pytest.raises(InvalidInputError, match="n_clusters must be an integer >= 1, got 0"):
        FuzzyCMeansClassifier(n_clusters=0).fit([[0.0], [1.0]], [0, 1])
    with pytest.raises(InvalidInputError, match="max_iter must be an integer >= 1, got 0"):
        FuzzyCMeansClassifier(max_iter=0).fit([[0.0], [1.0]], [0, 1])
    with pytest.raises(InvalidInputError, match="tol must be a finite number >= 0, got -1"):
        FuzzyCMeansClassifier(tol=-1).fit([[0.0], [1.0]], [0, 1])


def test_make_classifier_builds_each_baseline() -> None:
    assert CLASSIFIER_NAMES == ("adag", "dag", "ovo", "ovr", "knn", "fcm", "fcm_seeded", "lda")
    ovo = make_classifier("ovo", C=4.0, gamma=0.5)
    assert isinstance(ovo, SVC) and ovo.decision_function_shape == "ovo" and ovo.C == 4.0
    ovr = make_classifier("ovr", C=2.0)
    assert isinstance(ovr, OneVsRestClassifier) and ovr.estimator.kernel == "rbf" and ovr.estimator.C == 2.0
    assert make_classifier("knn").n_neighbors == 5
    assert isinstance(make_classifier("adag", C=3.0), ADAGClassifier)
    assert isinstance(make_classifier("dag"), DAGClassifier)
    assert make_classifier("fcm").n_clusters == 10
    assert make_classifier("fcm_seeded").init == "class_means"
    assert isinstance(make_classifier("lda"), LinearDiscriminantAnalysis)
    with pytest.raises(
        InvalidInputError, match="unknown classifier 'svm'; expected one of: adag, dag, ovo, ovr"
    ):
        make_classifier("svm")


def test_order_sensitivity_matches_direct_evaluation() -> None:
    X, y = _blobs(5, 4.0, n=250)
    svc = SVC(decision_function_shape="ovo").fit(X[::2], y[::2])
    res = order_sensitivity(svc, X[1::2], y[1::2], n_orders=20, random_state=0)
    assert res.orders.shape == (20, 5) and res.dag.accuracies.shape == (20,)
    for i in (0, 7):
        order = res.orders[i]
        assert res.adag.accuracies[i] == ADAGClassifier.from_svc(svc, order=order).score(X[1::2], y[1::2])
        assert res.dag.accuracies[i] == DAGClassifier.from_svc(svc, order=order).score(X[1::2], y[1::2])
    assert res.dag.range == pytest.approx(res.dag.max - res.dag.min)
    assert res.ovo_accuracy == pytest.approx(svc.score(X[1::2], y[1::2]), abs=0.01)
    again = order_sensitivity(ADAGClassifier.from_svc(svc), X[1::2], y[1::2], n_orders=20, random_state=0)
    assert np.array_equal(again.adag.accuracies, res.adag.accuracies)


def test_order_sensitivity_errors() -> None:
    X, y = _blobs(3, 1.0, n=60)
    svc = SVC().fit(X, y)
    with pytest.raises(InvalidInputError, match="n_orders must be an integer >= 1, got 0"):
        order_sensitivity(svc, X, y, n_orders=0)
    with pytest.raises(
        InvalidInputError, match=r"y_test must have shape \(60,\) to match X_test; got \(59,\)"
    ):
        order_sensitivity(svc, X, y[:-1])


def test_seeded_fcm_has_one_cluster_per_class_named_by_its_seed() -> None:
    X, y = _blobs(4, 1.0)
    y = np.array(["a", "b", "c", "d"])[y]
    est = FuzzyCMeansClassifier(n_clusters=10, init="class_means").fit(X, y)
    assert est.n_clusters_ == 4 and est.cluster_labels_.tolist() == ["a", "b", "c", "d"]
    means = np.array([X[y == c].mean(axis=0) for c in "abcd"])
    # the iterations move each centre only a little from its class mean on well-separated blobs
    assert np.abs(est.cluster_centers_ - means).max() < 0.5
    assert est.score(X, y) > 0.98
    with pytest.raises(
        InvalidInputError, match=r"unknown init 'kmeans'; expected one of: random, class_means$"
    ):
        FuzzyCMeansClassifier(init="kmeans").fit(X, y)

"""The few-row RBF one-vs-one decision values agree with libsvm's and give its labels."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.datasets import make_blobs
from sklearn.svm import SVC

from him.classify import ADAGClassifier, DAGClassifier, rbf_ovo
from him.classify.rbf_ovo import MAX_ROWS, ovo_decision


def _svc(k: int, gamma: float | str = 0.3, seed: int = 0, **kw: object) -> tuple[SVC, np.ndarray]:
    X, y = make_blobs(n_samples=30 * k, n_features=12, centers=k, cluster_std=3.0, random_state=seed)
    return SVC(kernel="rbf", gamma=gamma, C=2.0, decision_function_shape="ovo", **kw).fit(X, y), X


@pytest.mark.parametrize("k, gamma", [(3, 0.3), (5, "scale"), (10, 0.05)])
def test_values_are_libsvms_to_rounding(k: int, gamma: float | str) -> None:
    svc, X = _svc(k, gamma)
    rng = np.random.default_rng(k)
    rows = X[rng.choice(len(X), 40)] + rng.normal(0, 0.5, (40, X.shape[1]))
    for r in rows:
        d = ovo_decision(svc, r[None, :])
        assert d is not None and d.shape == (1, k * (k - 1) // 2)
        want = svc.decision_function(r[None, :])
        np.testing.assert_allclose(d, want, rtol=1e-9, atol=1e-12)
        assert np.array_equal(d >= 0, want >= 0)
    batch = ovo_decision(svc, rows[:MAX_ROWS])
    np.testing.assert_allclose(batch, svc.decision_function(rows[:MAX_ROWS]), rtol=1e-9, atol=1e-12)


def test_where_it_does_not_apply_it_says_so() -> None:
    svc, X = _svc(4)
    assert ovo_decision(svc, X[: MAX_ROWS + 1]) is None  # many rows: the SVC's own path
    assert ovo_decision(svc, X[:1].astype(np.float32)) is None
    assert ovo_decision(svc, X[:1, :5]) is None
    bad = X[:1].copy()
    bad[0, 3] = np.nan
    assert ovo_decision(svc, bad) is None  # the SVC then raises its own error
    assert ovo_decision(_svc(2)[0], X[:1]) is None  # binary: scikit-learn flips the sign
    assert (
        ovo_decision(SVC(kernel="linear", decision_function_shape="ovo").fit(X, _svc(4)[0].predict(X)), X[:1])
        is None
    )


def test_a_refit_is_noticed() -> None:
    svc, X = _svc(3)
    first = ovo_decision(svc, X[:1])
    X2, y2 = make_blobs(n_samples=90, n_features=12, centers=3, cluster_std=3.0, random_state=9)
    svc.fit(X2, y2)
    np.testing.assert_allclose(ovo_decision(svc, X[:1]), svc.decision_function(X[:1]), rtol=1e-9, atol=1e-12)
    assert not np.allclose(first, svc.decision_function(X[:1]))


@pytest.mark.parametrize("cls", [ADAGClassifier, DAGClassifier])
def test_uncertain_signs_go_to_the_svc(cls: type, monkeypatch: pytest.MonkeyPatch) -> None:
    X, y = make_blobs(n_samples=200, n_features=8, centers=6, cluster_std=4.0, random_state=3)
    est = cls(C=1.0, gamma=0.2).fit(X, y)
    one_by_one = [est.predict_validated(X[i : i + 1])[0] for i in range(len(X))]
    assert one_by_one == est.predict(X).tolist()
    monkeypatch.setattr(rbf_ovo, "_REL_TOL", 1e6)  # every value "too close to zero"
    assert ovo_decision(est.svc_, X[:1]) is None
    assert [est.predict_validated(X[i : i + 1])[0] for i in range(len(X))] == one_by_one

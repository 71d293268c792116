"""Wilson's interval, the cluster bootstrap and the causal vote, against values worked by hand."""

from __future__ import annotations

import numpy as np
import pytest

from him.errors import InvalidInputError
from him.evaluation.intervals import cluster_bootstrap_interval, wilson_interval
from him.evaluation.windows import causal_vote, check_windows_fit
from him.recognition.features import TrialData


@pytest.mark.parametrize(
    ("k", "n", "low", "high"),
    [
        (81, 100, 0.722212, 0.874852),  # by hand, z = 1.959964
        (0, 10, 0.0, 0.277533),  # z² / (n + z²) at 0 successes
        (10, 10, 0.722467, 1.0),
        (3, 4, 0.300642, 0.954413),
    ],
)
def test_wilson_interval_matches_the_formula(k, n, low, high) -> None:
    lo, hi, method = wilson_interval(k, n)
    assert method == "wilson"
    assert lo == pytest.approx(low, abs=1e-6) and hi == pytest.approx(high, abs=1e-6)


def test_wilson_interval_refuses_impossible_counts() -> None:
    with pytest.raises(InvalidInputError, match="needs n >= 1 decisions and 0 <= successes <= n, got 5 of 4"):
        wilson_interval(5, 4)
    with pytest.raises(InvalidInputError, match=r"confidence must be a number in \(0, 1\), got 95"):
        wilson_interval(1, 2, confidence=95)


def test_cluster_bootstrap_widens_for_correlated_decisions() -> None:
    rng = np.random.default_rng(0)
    trial_right = rng.random(40) < 0.7  # 40 trials, each right or wrong in all its 25 windows
    correct = np.repeat(trial_right, 25)
    clusters = np.repeat(np.arange(40), 25)
    w = wilson_interval(int(correct.sum()), correct.size)
    b = cluster_bootstrap_interval(correct, clusters, random_state=0)
    assert b.method == "cluster bootstrap"
    assert b.low <= correct.mean() <= b.high
    assert (b.high - b.low) > 3 * (w.high - w.low)  # 40 independent trials, not 1000 windows
    # one decision per cluster: the ordinary bootstrap, close to Wilson's interval over 1000 decisions
    iid = rng.random(1000) < 0.7
    b1 = cluster_bootstrap_interval(iid, np.arange(1000), random_state=0)
    w1 = wilson_interval(int(iid.sum()), 1000)
    assert b1.low == pytest.approx(w1.low, abs=0.01) and b1.high == pytest.approx(w1.high, abs=0.01)
    again = cluster_bootstrap_interval(correct, clusters, random_state=0)
    assert again == b


def test_cluster_bootstrap_refuses_bad_input() -> None:
    with pytest.raises(
        InvalidInputError, match=r"two \(n,\) arrays with n >= 1, got shapes \(3,\) and \(2,\)"
    ):
        cluster_bootstrap_interval([True, False, True], [0, 1])
    with pytest.raises(InvalidInputError, match="n_boot must be an integer >= 1, got 0"):
        cluster_bootstrap_interval([True], [0], n_boot=0)


def test_causal_vote_by_hand() -> None:
    pred = np.array([1, 2, 2, 1, 1, 3, 5, 5, 1])
    stream = np.array([0, 0, 0, 0, 0, 0, 1, 1, 1])
    # n = 3: [1] [1 2]→2 (tie: latest) [1 2 2]→2 [2 2 1]→2 [2 1 1]→1 [1 1 3]→1 | new trial: [5] [5 5] [5 5 1]
    assert causal_vote(pred, stream, 3).tolist() == [1, 2, 2, 2, 1, 1, 5, 5, 5]
    assert causal_vote(pred, stream, 2).tolist() == [1, 2, 2, 1, 1, 3, 5, 5, 1]
    assert causal_vote(pred, stream, 1).tolist() == pred.tolist()
    # the vote never looks ahead: changing a later window leaves every earlier decision alone
    later = pred.copy()
    later[5] = 2
    assert causal_vote(later, stream, 3)[:5].tolist() == causal_vote(pred, stream, 3)[:5].tolist()


@pytest.mark.parametrize("n", [0, -1, 1.5, True])
def test_vote_below_one_is_refused(n) -> None:
    with pytest.raises(InvalidInputError, match=r"vote must be an integer >= 1 \(windows voted over\)"):
        causal_vote([1, 2], [0, 0], n)


def test_window_check_names_the_shortest_trial() -> None:
    trials = [TrialData(np.zeros((n, 2), np.float32), 200.0) for n in (100, 30, 50)]
    check_windows_fit(trials, 0.15)  # 30 samples = 0.15 s: fits exactly
    with pytest.raises(
        InvalidInputError,
        match=r"a window of 0.2 s \(40 samples at 200 Hz\) is longer than the shortest trial, trial 1: 30 "
        r"samples \(0.150 s\)",
    ):
        check_windows_fit(trials, 0.2)


def test_cluster_interval_at_one_hundred_percent_is_wilsons_over_the_clusters() -> None:
    # no resample of an all-right set can differ: the percentile interval would be [1, 1]
    b = cluster_bootstrap_interval(np.ones(90, bool), np.repeat(np.arange(10), 9))
    assert b == (wilson_interval(10, 10).low, 1.0, "wilson over clusters")
    assert cluster_bootstrap_interval(np.zeros(4, bool), [0, 0, 1, 1]).high == wilson_interval(0, 2).high

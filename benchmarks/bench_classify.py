"""Classifier benchmark: ADAG prediction cost beside SVC.predict, accuracies of the paper's six
classifiers, the class-seeded FCM and LDA, and the node-order sensitivity of DAG and ADAG.

    python benchmarks/bench_classify.py [--quick]

A 10-class synthetic problem (make_classification, 1000 samples, 100 features of which 20 informative,
class_sep 1.5, standardised, 70/30 stratified split).
All SVM-based numbers use one fitted SVC (C = 1, γ = "scale").
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from sklearn.datasets import make_classification
from sklearn.model_selection import train_test_split
from sklearn.preprocessing import StandardScaler

from him.classify import ADAGClassifier, DAGClassifier, make_classifier, order_sensitivity


def _best_time(fn, repeats: int) -> float:
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer samples, repeats and orders")
    args = parser.parse_args()
    n, repeats, n_orders = (400, 5, 50) if args.quick else (1000, 20, 200)

    X, y = make_classification(
        n_samples=n, n_features=100, n_informative=20, n_redundant=10, n_classes=10,
        n_clusters_per_class=1, class_sep=1.5, flip_y=0.02, random_state=0,
    )  # fmt: skip
    X_tr, X_te, y_tr, y_te = train_test_split(X, y, test_size=0.3, stratify=y, random_state=0)
    scaler = StandardScaler().fit(X_tr)
    X_tr, X_te = scaler.transform(X_tr), scaler.transform(X_te)

    svc = make_classifier("ovo").fit(X_tr, y_tr)
    adag = ADAGClassifier.from_svc(svc)
    dag = DAGClassifier.from_svc(svc)
    t_svc = _best_time(lambda: svc.predict(X_te), repeats)
    t_adag = _best_time(lambda: adag.predict(X_te), repeats)
    t_dag = _best_time(lambda: dag.predict(X_te), repeats)
    print(f"prediction of {len(X_te)} samples, best of {repeats}:")
    print(f"  SVC.predict (OvO)  {t_svc * 1e3:8.2f} ms")
    print(f"  ADAG.predict       {t_adag * 1e3:8.2f} ms   ratio {t_adag / t_svc:.2f}x")
    print(f"  DAG.predict        {t_dag * 1e3:8.2f} ms   ratio {t_dag / t_svc:.2f}x")

    print("test accuracy:")
    fitted = {"ovo": svc, "dag": dag, "adag": adag}
    for name in ("ovo", "dag", "adag", "ovr", "knn", "fcm", "fcm_seeded", "lda"):
        params = {"random_state": 0} if name == "fcm" else {}
        model = fitted.get(name) or make_classifier(name, **params).fit(X_tr, y_tr)
        print(f"  {name:10s} {model.score(X_te, y_te):.4f}")

    res = order_sensitivity(svc, X_te, y_te, n_orders=n_orders, random_state=0)
    print(f"node-order sensitivity over {n_orders} random orders (OvO {res.ovo_accuracy:.4f}):")
    for name, s in (("DAG", res.dag), ("ADAG", res.adag)):
        spread = f"min {s.min:.4f}  max {s.max:.4f}  range {s.range:.4f}"
        print(f"  {name:5s} mean {s.mean:.4f}  std {s.std:.4f}  {spread}")


if __name__ == "__main__":
    main()

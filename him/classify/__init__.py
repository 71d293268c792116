"""Multiclass classifiers of the paper: ADAG-SVM, DAG-SVM, the OvO/OvR/KNN/FCM baselines (and LDA, the
class-seeded FCM), the (C, γ) search and the node-order sensitivity analysis."""

from typing import TYPE_CHECKING

from him._lazy import attach

if TYPE_CHECKING:  # imported on first use at run time: see him._lazy
    from him.classify.baselines import (
        CLASSIFIER_NAMES,
        make_classifier,
        make_fcm_seeded,
        make_knn,
        make_lda,
        make_ovo,
        make_ovr,
    )
    from him.classify.fcm import FCM_INITS, FuzzyCMeansClassifier, fcm_memberships
    from him.classify.graphs import (
        GraphTrace,
        adag_predict,
        adag_predict_lazy,
        adag_trace,
        dag_predict,
        dag_predict_lazy,
        dag_trace,
        ovo_vote,
        pair_index_table,
        pair_list,
    )
    from him.classify.order import OrderSensitivity, OrderSummary, order_sensitivity
    from him.classify.pairwise import ADAGClassifier, DAGClassifier
    from him.classify.search import (
        C_EXPONENTS,
        GAMMA_EXPONENTS,
        PairSearchResult,
        RefinementStep,
        SearchResult,
        grid_search,
        grid_search_per_pair,
        search_folds,
    )

__all__ = [
    "CLASSIFIER_NAMES",
    "C_EXPONENTS",
    "FCM_INITS",
    "GAMMA_EXPONENTS",
    "ADAGClassifier",
    "DAGClassifier",
    "FuzzyCMeansClassifier",
    "GraphTrace",
    "OrderSensitivity",
    "OrderSummary",
    "PairSearchResult",
    "RefinementStep",
    "SearchResult",
    "adag_predict",
    "adag_predict_lazy",
    "adag_trace",
    "dag_predict",
    "dag_predict_lazy",
    "dag_trace",
    "fcm_memberships",
    "grid_search",
    "grid_search_per_pair",
    "make_classifier",
    "make_fcm_seeded",
    "make_knn",
    "make_lda",
    "make_ovo",
    "make_ovr",
    "order_sensitivity",
    "ovo_vote",
    "pair_index_table",
    "pair_list",
    "search_folds",
]

__getattr__, __dir__ = attach(__name__, __file__)

"""Names of the classifiers :func:`~him.classify.baselines.make_classifier` makes.

A module without imports, so that the ``him`` command lists the choices without loading scikit-learn.
"""

__all__ = ["CLASSIFIER_NAMES"]

CLASSIFIER_NAMES: tuple[str, ...] = ("adag", "dag", "ovo", "ovr", "knn", "fcm", "fcm_seeded", "lda")
"""Valid classifier names: the paper's six methods, the class-seeded FCM and LDA."""

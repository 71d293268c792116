"""The paper's evaluation: protocols (within-subject, leave one subject out, cross-session), trial and
window modes, results with confidence intervals, the report and its figures."""

from typing import TYPE_CHECKING

from him._lazy import attach

if TYPE_CHECKING:  # imported on first use at run time: see him._lazy
    from him.evaluation.experiment import run_experiment
    from him.evaluation.experiment_config import (
        DEFAULT_PROTOCOLS,
        PAPER_SPLITS,
        PROTOCOLS,
        SESSION_PAIRS,
        ExperimentConfig,
    )
    from him.evaluation.export import result_json
    from him.evaluation.intervals import Interval, cluster_bootstrap_interval, wilson_interval
    from him.evaluation.protocols import Fold, protocol_folds, within_splits
    from him.evaluation.report import check_report_target, write_report
    from him.evaluation.report_markdown import (
        PAPER_ACCURACY,
        PAPER_PROCESSING_S,
        format_accuracy,
        paper_accuracy,
        render_markdown,
    )
    from him.evaluation.results import (
        AccuracyInterval,
        Decisions,
        ExperimentResult,
        FoldRecord,
        OrderResult,
        Timing,
        TrialTable,
    )
    from him.evaluation.windows import causal_vote, check_windows_fit

__all__ = [
    "DEFAULT_PROTOCOLS",
    "PAPER_ACCURACY",
    "PAPER_PROCESSING_S",
    "PAPER_SPLITS",
    "PROTOCOLS",
    "SESSION_PAIRS",
    "AccuracyInterval",
    "Decisions",
    "ExperimentConfig",
    "ExperimentResult",
    "Fold",
    "FoldRecord",
    "Interval",
    "OrderResult",
    "Timing",
    "TrialTable",
    "causal_vote",
    "check_report_target",
    "check_windows_fit",
    "cluster_bootstrap_interval",
    "format_accuracy",
    "paper_accuracy",
    "protocol_folds",
    "render_markdown",
    "result_json",
    "run_experiment",
    "wilson_interval",
    "within_splits",
    "write_report",
]

__getattr__, __dir__ = attach(__name__, __file__)

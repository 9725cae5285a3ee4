"""Evaluation suites: the paper's experiments in simulation, judged by the physics checks.

``clasp eval NAME`` dispatches to :func:`core.evaluation.cli.eval_main`; suites are declared in
:mod:`core.evaluation.suites`, trials run in :mod:`core.evaluation.trials` (one fresh World each,
in worker processes), and :mod:`core.evaluation.report` writes JSON, Markdown and figures.
"""

from core.evaluation.records import PAPER, summarize, summarize_gap
from core.evaluation.suites import SUITES, run_suite

__all__ = ["PAPER", "SUITES", "run_suite", "summarize", "summarize_gap"]

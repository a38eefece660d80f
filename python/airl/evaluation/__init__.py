"""Evaluation: the paper's experiment over methods, tracks, directions and attempts."""

from airl.evaluation.experiment import FIELDS, RunSpec, evaluate, plan, read_rows, run_one

__all__ = ["FIELDS", "RunSpec", "evaluate", "plan", "read_rows", "run_one"]

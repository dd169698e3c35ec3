"""Scores of a learned domain: path F1 against the ground truth (PSALM-V appendix D)."""

from app.metrics.f1 import ActionF1, F1Report, action_paths, f1_score

__all__ = ["ActionF1", "F1Report", "action_paths", "f1_score"]

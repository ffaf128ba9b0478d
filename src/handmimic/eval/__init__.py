"""Evaluation: metrics, the movement benchmark, the speed benchmark, reports."""

"""Learning-side evaluation: every wind estimator on the same test rows and the same noisy
inputs (`evaluation.report`: ``wf-evaluate-estimators`` / ``scripts/evaluate_estimators.py``),
its figures (`evaluation.figures`), and the issue-11 goal table from reports
(`evaluation.goals`). Imports `cnn` and `wind_factory`; nothing imports it.

May import: `cnn` and `wind_factory`. Nothing imports it.
"""

"""Evaluation: run a policy over levels of the challenge tasks, in parallel, and report.

The main process never builds a simulator: worker processes (or Ray actors) own one env each
and stream episode records back; the main process writes them to ``episodes.jsonl`` and
derives every summary from that file. ``python -m az_manipulator.evaluation --help``.
"""

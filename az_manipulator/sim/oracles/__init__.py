"""Privileged scripted oracles: simulation-side controllers that read the simulator's state.

They show that a rebuilt task is solvable through the normal action interface. Policies must
never import this package (it lives under ``az_manipulator.sim``, which policies do not use).
"""
from .bucket import BucketOracle
from .cabinet import CabinetOracle
from .chair import ChairOracle

__all__ = ["BucketOracle", "CabinetOracle", "ChairOracle"]

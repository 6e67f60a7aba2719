"""Simulation side: robots, procedural objects and the four challenge tasks on ManiSkill3.
Policies never import this package."""

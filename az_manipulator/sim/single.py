"""The one SAPIEN object behind a ManiSkill3 wrapper.

ManiSkill3 batches every actor, link, joint and articulation over its sub-scenes (``_objs`` holds
one SAPIEN object per sub-scene, for GPU-parallel simulation). The challenge runs one scene on
the CPU, so each wrapper holds exactly one object: :func:`only` returns it, and says so loudly
if a wrapper ever holds more (a batched env would need per-scene code everywhere).
"""
from __future__ import annotations


def only(entity):
    """The single SAPIEN object (physx articulation, link, joint or entity) of a ManiSkill3 wrapper."""
    objs = entity._objs
    if len(objs) != 1:
        raise ValueError(f"{type(entity).__name__} {getattr(entity, 'name', '')!r} holds {len(objs)} sub-scene "
                         "objects; the challenge envs run exactly one scene")
    return objs[0]

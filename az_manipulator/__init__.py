"""az-manipulator: classic-robotics controllers for the ManiSkill 2021 challenge tasks.

Importing the package registers ``OpenCabinetDrawer-v0``, ``OpenCabinetDoor-v0``,
``PushChair-v0`` and ``MoveBucket-v0`` with gymnasium; the simulator itself is only imported
when one of them is made, so policies can import ``az_manipulator`` without it.
"""
__version__ = "0.1.0"

TASK_IDS = ("OpenCabinetDrawer-v0", "OpenCabinetDoor-v0", "PushChair-v0", "MoveBucket-v0")


def _register() -> None:
    import gymnasium as gym

    from .sim.tasks.registry_ids import register_lazy

    register_lazy(gym)


_register()

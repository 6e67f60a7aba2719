"""Registers the task ids with gymnasium without importing the simulator."""
from __future__ import annotations

MAX_EPISODE_STEPS = 200  # contract; duplicated from contract.py to keep this import light
TASK_CLASSES = {
    "OpenCabinetDrawer-v0": "az_manipulator.sim.tasks.open_cabinet:OpenCabinetDrawerEnv",
    "OpenCabinetDoor-v0": "az_manipulator.sim.tasks.open_cabinet:OpenCabinetDoorEnv",
    "PushChair-v0": "az_manipulator.sim.tasks.push_chair:PushChairEnv",
    "MoveBucket-v0": "az_manipulator.sim.tasks.move_bucket:MoveBucketEnv",
}


def register_lazy(gym) -> None:
    for env_id, cls in TASK_CLASSES.items():
        if env_id not in gym.registry:
            gym.register(env_id, entry_point="az_manipulator.sim.tasks.registry:make_challenge_env",
                         kwargs={"env_class": cls}, max_episode_steps=MAX_EPISODE_STEPS,
                         disable_env_checker=True)

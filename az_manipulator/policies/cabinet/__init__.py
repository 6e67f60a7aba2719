"""The cabinet tasks' policies (OpenCabinetDrawer, OpenCabinetDoor): perception (:mod:`.perception`
handle and grasps, :mod:`.opening` drawer / door state), the episode's state (:mod:`.episode`),
behaviours (:mod:`.behaviours`, :mod:`.opening_behaviours`), trees (:mod:`.tree`), config
(:mod:`.config`) and the policies (:mod:`.policy`)."""
from az_manipulator.policies.cabinet.policy import OpenCabinetDoorPolicy, OpenCabinetDrawerPolicy

__all__ = ["OpenCabinetDoorPolicy", "OpenCabinetDrawerPolicy"]

"""Numbers fixed by the task contract (``docs/tasks.md``). Not tunable: changing one
changes the benchmark. Policy parameters live in ``configs/`` instead."""
import numpy as np

SIM_FREQ = 500  # Hz physics
CONTROL_TICK_FREQ = 100  # Hz, the robot's joint controllers
POLICY_FREQ = 20  # Hz, one env.step
STEP_DT = 1.0 / POLICY_FREQ
MAX_EPISODE_STEPS = 200
SUCCESS_HOLD_STEPS = 10  # every flag must hold this many consecutive steps

# Robot actuation (action in [-1, 1] mapped linearly onto these ranges)
BASE_LIN_VEL = 0.5  # m/s, robot frame
BASE_YAW_RATE = 3.14  # rad/s
HEIGHT_VEL = 0.5  # m/s
ARM_JOINT_VEL = 3.14  # rad/s
FINGER_POS_RANGE = (0.0, 0.04)  # m: action [-1, 1] maps linearly onto the finger joint range;
# 0 keeps the start opening (0.02), so in practice the sign opens (+) or closes (-)
BASE_DAMPING = 1000.0
ARM_DAMPING = 100.0
LOWPASS_CUTOFF_HZ = 40.0
FINGER_FRICTION = 2.0
# Not in the contract: finger drive of a position-controlled Panda gripper (ManiSkill's values).
FINGER_STIFFNESS = 1e3
FINGER_DAMPING = 1e2
FINGER_FORCE_LIMIT = 100.0

# Start pose of each arm and finger: robot_geometry.START_ARM_QPOS / START_FINGER_QPOS (sim-free, both sides use them)
START_HEIGHT = {"OpenCabinetDrawer": 1e-4, "OpenCabinetDoor": 1e-4, "PushChair": 0.9, "MoveBucket": 0.5}

# Cameras: on the mobile base, turn with it, do not rise with the height actuator
CAMERA_WIDTH = 400
CAMERA_HEIGHT = 160
CAMERA_FOVY = np.pi / 3
CAMERA_NEAR = 0.1
CAMERA_FAR = 10.0
CAMERA_PITCH_DOWN = np.pi / 4
CAMERA_YAWS = (0.0, 2 * np.pi / 3, -2 * np.pi / 3)
CAMERA_MOUNT_HEIGHT = {"OpenCabinetDrawer": 1.5, "OpenCabinetDoor": 1.5, "PushChair": 2.0, "MoveBucket": 1.5}

# Cabinet tasks
CABINET_JOINT_FRICTION = (0.05, 0.15)
CABINET_JOINT_DAMPING = (5.0, 20.0)
CABINET_SURFACE_FRICTION = 1.0
CABINET_OPEN_FRACTION = 0.9
CABINET_MAX_V = 0.1
CABINET_MAX_ANG_V = 1.0
CABINET_ROBOT_DIST = (1.6, 1.8)
CABINET_ROBOT_ANGLE = (0.9 * np.pi, 1.1 * np.pi)
CABINET_ROBOT_CENTER = (0.0, 0.8)
CABINET_ROBOT_YAW_NOISE = 0.05 * np.pi

"""PID, low-pass filter, action mapping and the joint controller."""
import math

import numpy as np
import pytest

from az_manipulator.control import (PID, ControlConfig, FingerCommand, JointController, LowPassFilter,
                                    velocities_to_action)
from az_manipulator.planar import wrap_angle, world_to_robot_xy


@pytest.fixture(scope="module")
def config():
    return ControlConfig.load()


def test_default_config_holds_the_paper_gains(config):
    g = config.pid
    assert (g.base_translation.kp, g.base_translation.ki, g.base_translation.kd) == (20.0, 0.5, 0.0)
    assert (g.height.kp, g.height.ki, g.height.kd) == (20.0, 0.5, 0.0)
    assert (g.arm.kp, g.arm.ki, g.arm.kd) == (10.0, 2.0, 0.0)
    assert (g.base_rotation.kp, g.base_rotation.ki, g.base_rotation.kd) == (0.5, 0.2, 0.0)
    assert config.dt_s == 0.05
    assert (config.low_pass.fs_hz, config.low_pass.fc_hz) == (100.0, 40.0)


def test_pid_step_response_converges_on_an_integrator_plant():
    pid = PID(kp=10.0, ki=2.0, kd=0.0, dt=0.05)  # the paper's arm gains
    x, target, xs = 0.0, 1.0, []
    for _ in range(400):
        x += float(pid.step(target - x)) * 0.05  # the plant: a velocity-commanded joint
        xs.append(x)
    xs = np.array(xs)
    assert np.argmax(xs > 0.9) <= 5  # 90 % within a quarter second
    assert xs.max() < 1.05  # small overshoot: the integral stores little on the way up
    assert xs[-1] == pytest.approx(target, abs=1e-3)


def test_pid_terms():
    pid = PID(kp=2.0, ki=1.0, kd=0.5, dt=0.1)
    assert pid.step(1.0) == pytest.approx(2.0 + 1.0 * 0.1 + 0.0)  # no derivative on the first step
    assert pid.step(3.0) == pytest.approx(6.0 + 1.0 * 0.4 + 0.5 * 20.0)


def test_pid_output_is_clipped():
    pid = PID(kp=100.0, output_limits=(-0.5, 0.5))
    assert pid.step(1.0) == 0.5
    assert pid.step(-1.0) == -0.5


def test_pid_windup_is_bounded_and_recovers_quickly():
    pid = PID(kp=1.0, ki=5.0, dt=0.05, output_limits=(-1.0, 1.0))
    for _ in range(1000):  # a long saturated stretch
        pid.step(10.0)
    assert abs(pid.ki * pid.integral) <= 1.0 + 1e-12
    # once the error reverses, the output leaves +1 at once instead of unwinding for seconds
    assert pid.step(-0.5) < 1.0
    outs = [float(pid.step(-0.5)) for _ in range(3)]
    assert outs[-1] < 0.0


def test_pid_vector_signals_keep_separate_state():
    pid = PID(kp=[1.0, 1.0], ki=[1.0, 1.0], dt=0.1, size=2)
    pid.step([1.0, 0.0])
    np.testing.assert_allclose(pid.integral, [0.1, 0.0])


def test_separate_pid_instances_do_not_share_state():
    a, b = PID(1.0, 1.0), PID(1.0, 1.0)
    for _ in range(5):
        a.step(1.0)
    assert b.integral == 0.0 and b.prev_error is None
    assert b.step(1.0) == pytest.approx(1.0 + 0.05)


def test_low_pass_alpha_and_convergence():
    lp = LowPassFilter(fs=100.0, fc=40.0)
    rc, dt = 1 / (2 * math.pi * 40.0), 0.01
    assert lp.alpha == pytest.approx(dt / (rc + dt))
    first = lp.step(1.0)
    assert first == pytest.approx(lp.alpha)
    for _ in range(50):
        y = lp.step(1.0)
    assert y == pytest.approx(1.0, abs=1e-6)


def test_low_pass_smooths_a_jump_more_with_a_lower_cutoff():
    fast, slow = LowPassFilter(100.0, 40.0), LowPassFilter(100.0, 5.0)
    assert slow.step(1.0) < fast.step(1.0) < 1.0


def test_low_pass_vector_and_reset():
    lp = LowPassFilter(initial=np.zeros(3))
    lp.step([1.0, 2.0, 3.0])
    lp.reset()
    np.testing.assert_array_equal(lp.y, np.zeros(3))


def test_world_to_robot_frame_at_yaw_90_degrees():
    # facing world +y, a world +x motion is towards the robot's right: robot -y
    np.testing.assert_allclose(world_to_robot_xy([1.0, 0.0], math.pi / 2), [0.0, -1.0], atol=1e-12)
    np.testing.assert_allclose(world_to_robot_xy([0.0, 1.0], math.pi / 2), [1.0, 0.0], atol=1e-12)


def test_velocities_to_action_scales_rotates_and_clips(config):
    r = config.action_ranges
    qdot = np.zeros(13)
    qdot[0] = 0.25          # world +x, half range
    qdot[2] = 6.28          # far beyond the yaw range
    qdot[3] = -0.25
    qdot[4] = 1.57
    a = velocities_to_action(qdot, math.pi / 2, r, "single", {"right": FingerCommand.CLOSE})
    np.testing.assert_allclose(a[:2], [0.0, -0.5], atol=1e-12)
    assert a[2] == 1.0 and a[3] == pytest.approx(-0.5) and a[4] == pytest.approx(0.5)
    np.testing.assert_array_equal(a[11:13], [-1.0, -1.0])
    assert np.all(np.abs(a) <= 1.0)


def test_fingers_open_by_default_and_per_side():
    r = ControlConfig.load().action_ranges
    a = velocities_to_action(np.zeros(22), 0.0, r, "dual", {"left": FingerCommand.CLOSE})
    np.testing.assert_array_equal(a[11:13], [1.0, 1.0])
    np.testing.assert_array_equal(a[20:22], [-1.0, -1.0])


@pytest.mark.parametrize("angle,wrapped", [(0.0, 0.0), (3 * math.pi / 2, -math.pi / 2), (-3 * math.pi / 2, math.pi / 2),
                                           (2 * math.pi + 0.1, 0.1), (-0.1, -0.1)])
def test_wrap_angle(angle, wrapped):
    assert wrap_angle(angle) == pytest.approx(wrapped)


def test_joint_controller_turns_the_short_way(config):
    c = JointController("single", config)
    q, target = np.zeros(13), np.zeros(13)
    q[2], target[2] = math.radians(170), math.radians(-170)  # 20 degrees apart across +-pi
    qdot = c.velocities(q, target)
    assert qdot[2] > 0  # counter-clockwise through pi, not 340 degrees back


def test_joint_controller_world_frame_base_error(config):
    c = JointController("single", config)
    q = np.zeros(13)
    q[2] = math.pi / 2
    target = q.copy()
    target[0] = 0.01  # world +x: the robot's right when it faces +y
    a = c.step(q, target)
    assert a[0] == pytest.approx(0.0, abs=1e-12) and a[1] < 0


def test_joint_controller_one_pid_per_group(config):
    c = JointController("dual", config)
    assert set(c.pids) == {"base_translation", "base_rotation", "height", "arm_right", "arm_left"}
    assert len({id(p) for p in c.pids.values()}) == len(c.pids)
    q, target = np.zeros(22), np.zeros(22)
    target[4] = 0.1  # only the right arm has an error
    for _ in range(5):
        c.step(q, target)
    assert np.all(c.pids["arm_left"].integral == 0.0)
    assert c.pids["arm_right"].integral[0] > 0
    assert c.pids["arm_right"].kp[0] == 10.0 and c.pids["base_rotation"].kp[0] == 0.5


def test_joint_controller_action_in_range_and_fingers(config):
    c = JointController("single", config)
    rng = np.random.default_rng(0)
    for _ in range(20):
        a = c.step(rng.uniform(-3, 3, 13), rng.uniform(-3, 3, 13), {"right": FingerCommand.CLOSE})
        assert a.shape == (13,) and np.all(np.abs(a) <= 1.0)
        np.testing.assert_array_equal(a[11:], [-1.0, -1.0])


def test_joint_controller_normalized_gains_mode(config):
    from dataclasses import replace
    c = JointController("single", replace(config, gains_act_on="normalized_action",
                                          low_pass=replace(config.low_pass, enabled=False)))
    q, target = np.zeros(13), np.zeros(13)
    target[4] = 0.01
    a = c.step(q, target)
    assert a[4] == pytest.approx(10.0 * 0.01 + 2.0 * 0.01 * 0.05)  # PID output is the action itself

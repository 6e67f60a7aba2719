"""CloseGripper on a hand-built episode (no simulator): fingers that stop or creep shut well
wider than the part once close_steps are over are dragging on the front (a real microwave's
closed 80 -> 68 mm in 9 steps and the swing left the handle): the hand backs off until they
close, and the close waits for them to settle."""
import pytest

from az_manipulator.policies.cabinet.behaviours import FINGER_WIDTH
from az_manipulator.policies.cabinet.config import CabinetPolicyConfig
from test_door_swing import close_on_board, door_cfg


def run_close(board, close, widths):
    """Tick the close over ``widths`` (one finger opening a step); the x of each target it sends."""
    xs = []
    for step, width in enumerate(widths):
        board.set(FINGER_WIDTH, width)
        close.steps = step
        close.observe()
        cmd = close.command()
        xs.append(cmd.gripper_targets[0].position[0] if cmd.gripper_targets else None)
    return xs


CREEPING = [0.078, 0.076, 0.074, 0.073, 0.072, 0.071, 0.0698, 0.0685]  # 1-1.3 mm a step from step 3 on


@pytest.mark.parametrize("task", ["OpenCabinetDoor", "OpenCabinetDrawer"])
def test_fingers_creeping_shut_after_close_steps_back_the_hand_off(task):
    cfg = CabinetPolicyConfig.load(task, "default")
    m = cfg.motion
    assert m.unjam_dragging
    board, close = close_on_board(cfg)
    close.part_width_m = lambda: 0.018  # an 18 mm handle: at ~70 mm they are not on it
    xs = run_close(board, close, CREEPING)
    assert xs[:m.close_steps] == [None] * m.close_steps  # they moved at once: closing where the grasp put them
    assert xs[m.close_steps] == pytest.approx(-0.3 - m.unjam_step_m)  # then backing off along the approach
    assert not close.done()
    # Freed, they close at full speed: not done mid-stroke, done once they settle on the bar.
    board.set(FINGER_WIDTH, 0.050)
    close.observe()
    close.steps += 1
    assert not close.done()
    for width in (0.030, 0.030):
        board.set(FINGER_WIDTH, width)
        close.observe()
        close.steps += 1
    assert close.still and close.done()


def test_fingers_creeping_shut_onto_the_part_or_behind_a_bar_are_left_to_close():
    cfg = door_cfg()
    board, close = close_on_board(cfg)
    close.part_width_m = lambda: 0.018
    xs = run_close(board, close, [0.078, 0.050, 0.030, 0.020, 0.012, 0.007, 0.005, 0.004, 0.003])  # a hook's last mm
    assert xs == [None] * len(xs) and not close.jammed()
    board2, close2 = close_on_board(cfg)  # the handle's extent unknown: no width to judge by
    xs = run_close(board2, close2, CREEPING)
    assert xs == [None] * len(xs)


def test_fingers_stopped_far_wider_than_the_part_are_held_off_it():
    cfg = door_cfg()
    board, close = close_on_board(cfg)
    close.part_width_m = lambda: 0.018  # the bar's seen extent across the closing line
    widths = [0.080, 0.070, 0.060, 0.050, 0.047, 0.047, 0.047, 0.047]  # stopped at 47 mm on an 18 mm bar
    xs = run_close(board, close, widths)
    assert close.still and close.jammed() and not close.done()
    assert xs[-1] is not None and xs[-1] < -0.3  # backing off
    close.part_width_m = lambda: 0.040  # a 40 mm part: 47 mm is on it
    assert not close.jammed() and close.done()


@pytest.mark.parametrize("task,variant", [("OpenCabinetDoor", "paper"), ("OpenCabinetDrawer", "paper")])
def test_where_off_creeping_fingers_close_where_the_grasp_put_them(task, variant):
    cfg = CabinetPolicyConfig.load(task, variant)
    assert not cfg.motion.unjam_dragging
    board, close = close_on_board(cfg)
    xs = run_close(board, close, CREEPING)
    assert xs == [None] * len(CREEPING)
    close.steps = cfg.motion.close_steps + 3
    assert close.done() == close.holding()  # the close ends as it did, mid-creep

"""When a door attempt moves on, on hand-built episodes (no simulator): the grasp closes on the
pose and settled, or stopped short and still for ``motion.blocked_steps`` (the palm on a deep
grip's front), never while it is still far off or moving; a sparsely seen handle is merged for
``handle.min_steps`` steps in view."""
import numpy as np
import pytest

from az_manipulator.policies.cabinet.behaviours import TCP, TCP_SPEED, Grasp
from az_manipulator.policies.cabinet.config import CabinetPolicyConfig
from az_manipulator.policies.cabinet.perception import estimate_handle
from test_edge_grip import FakeRobot, door_cfg, episode_on_board


def grasp_short_of_pose(cfg, short_m: float):
    """A Grasp whose approach has all been issued, the TCP ``short_m`` behind its pose."""
    board, e = episode_on_board(cfg)
    p_W, R_WG = e.handle_p.copy(), np.eye(3)  # approach along +z
    e.choose_grasp = lambda index, R_now: (p_W, R_WG, R_WG[:, 2])
    grasp = Grasp("Grasp", board, FakeRobot(), cfg)
    grasp.initialise()
    grasp.ramp.s_m = grasp.ramp.back_m
    X = np.eye(4)
    X[:3, 3] = p_W - R_WG[:, 2] * short_m
    board.set(TCP, X)
    board.set(TCP_SPEED, 0.0)
    return board, grasp


def ticks_until_done(grasp, most: int) -> int | None:
    for tick in range(1, most + 1):
        grasp.observe()
        if grasp.done():
            return tick
        grasp.steps += 1
    return None


def test_a_grasp_stopped_short_and_still_closes_after_the_blocked_steps():
    cfg = door_cfg()
    assert cfg.motion.blocked_steps == 3
    _, grasp = grasp_short_of_pose(cfg, 0.007)  # outside the grasp's 4 mm, inside reached_pos_m
    assert ticks_until_done(grasp, 10) == 3


def test_without_blocked_steps_it_waits_for_the_budget():
    cfg = door_cfg()
    cfg.motion.blocked_steps = 0
    _, grasp = grasp_short_of_pose(cfg, 0.007)
    assert ticks_until_done(grasp, cfg.tree.grasp_steps) == cfg.tree.grasp_steps


@pytest.mark.parametrize("short_m,speed", [(0.03, 0.0), (0.007, 0.05)])
def test_a_hand_far_off_or_still_moving_does_not_close_early(short_m, speed):
    cfg = door_cfg()
    board, grasp = grasp_short_of_pose(cfg, short_m)
    board.set(TCP_SPEED, speed)
    assert ticks_until_done(grasp, cfg.tree.grasp_steps - 2) is None


def test_on_the_pose_and_settled_it_closes_at_once():
    _, grasp = grasp_short_of_pose(door_cfg(), 0.002)
    assert ticks_until_done(grasp, 5) == 1


def test_the_paper_variant_keeps_the_seed_close():
    assert door_cfg("paper").motion.blocked_steps == 0


@pytest.mark.parametrize("variant,ready_at", [("default", 3), ("paper", 10)])
def test_a_sparsely_seen_handle_is_ready_after_its_steps_in_view(variant, ready_at):
    # The base holds still while the handle merges, so a still view adds no points: the default
    # goes on after 3 steps, the seed waited 10 (a fridge's 16 cm grip: 30 points from 1.7 m).
    handle_cfg = CabinetPolicyConfig.load("OpenCabinetDoor", variant).handle
    rng = np.random.default_rng(0)
    handle = np.array([-0.3, 0.0, 0.5]) + rng.normal(0, 0.01, (30, 3))
    assert len(handle) < handle_cfg.min_points
    ready = [estimate_handle(handle, np.empty((0, 3)), steps, handle_cfg).ready for steps in range(1, 12)]
    assert ready.index(True) + 1 == ready_at and all(ready[ready_at - 1:])

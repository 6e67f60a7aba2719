"""A pinch on a thin part (no simulator): the squeeze of the finger drives grows with the width
they close on, so a narrow part turns the door slower, lets go for the push once the door is
ajar, and a horizontal bar on a side door is grasped nearer its free edge (more lever)."""
import numpy as np
import pytest

from az_manipulator.policies.cabinet import opening as O
from az_manipulator.policies.cabinet import perception as P
from az_manipulator.policies.cabinet.behaviours import FINGER_WIDTH
from az_manipulator.policies.cabinet.episode import CabinetEpisode
from az_manipulator.policies.cabinet.opening_behaviours import squeeze_factor
from test_door_swing import door_cfg, swing_on_board


@pytest.mark.parametrize("width,share", [(0.005, 0.25), (0.010, 0.5), (0.020, 1.0), (0.045, 1.0)])
def test_the_pace_share_is_the_width_over_the_full_width(width, share):
    d = door_cfg(pinch_full_width_m=0.02).door
    assert squeeze_factor(d, width) == pytest.approx(share)
    assert squeeze_factor(door_cfg(pinch_full_width_m=0.0).door, width) == 1.0


def settle(board, swing, width):
    for w in (0.040, width, width, width, width):  # closing, then still on the part
        board.set(FINGER_WIDTH, w)
        swing.observe()


def test_a_pinch_on_a_10_mm_bar_turns_the_door_at_half_the_pace_a_wide_one_at_full():
    cfg = door_cfg(pinch_full_width_m=0.02)
    board, thin = swing_on_board(cfg, 0.054)
    settle(board, thin, 0.010)
    assert thin.pinched and thin.fingers.settled_m == pytest.approx(0.010)
    assert thin.pace() == pytest.approx((0.5 * thin.speed_rad_s, 0.5 * thin.lead_rad))
    board2, wide = swing_on_board(cfg, 0.054)
    settle(board2, wide, 0.030)
    assert wide.pace() == pytest.approx((wide.speed_rad_s, wide.lead_rad))


@pytest.mark.parametrize("handover", [True, False])
def test_a_weak_pinch_lets_go_for_the_push_once_the_door_is_ajar(handover):
    cfg = door_cfg(pinch_full_width_m=0.02, weak_pinch_to_push=handover, push_pace_rad_s=0.3)
    d = cfg.door
    board, swing = swing_on_board(cfg, 0.054)
    settle(board, swing, 0.010)
    e = swing.episode
    e.progress = 0.05  # the free edge of the 55 cm door 2.7 cm out: no room for the hand yet
    swing.hand_angle = lambda: e.progress
    assert swing.handed_to_push() is None and swing.failure() is None
    e.progress = d.push_min_gap_m / e.hinge.width_m + 0.01  # 10 cm out
    if not handover:
        assert swing.failure() is None
        return
    reason = swing.failure()
    assert reason is not None and "weak pinch (10.0 mm, 50% of the pace: " in reason and "the push takes it" in reason
    for width in (0.030, 0.016):  # a 30 mm grip at full pace, a 16 mm one at 80 % (0.32 rad/s): above
        board2, firm = swing_on_board(cfg, 0.054)  # the 0.3 rad/s a push averages here, they swing on
        settle(board2, firm, width)
        firm.episode.progress = e.progress
        firm.hand_angle = lambda: e.progress
        assert firm.pace()[0] >= d.push_pace_rad_s and firm.failure() is None


def test_paper_keeps_the_seeds_pace_and_ranking():
    d = door_cfg("paper").door
    assert (d.pinch_full_width_m, d.weak_pinch_to_push, d.lever_weight) == (0.0, False, 0.0)
    assert squeeze_factor(d, 0.005) == 1.0


def bar_episode(lever_weight):
    """A closed left-hinged door (hinge at y = 0.3, 0.55 m wide) with a horizontal 10 mm bar from
    y = -0.2 to 0.0 (its free end towards -y), seen from the front."""
    cfg = door_cfg(lever_weight=lever_weight)
    e = CabinetEpisode(cfg, "door")
    e.hinge = O.Hinge(-0.25, 0.3, -1.0, 0.55)
    ys = np.linspace(-0.2, 0.0, 81)
    zs = np.linspace(0.295, 0.305, 5)
    pts = np.array([[-0.29, y, z] for y in ys for z in zs])
    face = np.array([[-0.27, y, z] for y in np.linspace(-0.25, 0.3, 30) for z in np.linspace(0.1, 0.5, 20)])
    e.handle = P.estimate_handle(pts, face, 10, cfg.handle)
    return e, P.grasp_candidates(e.handle, pts, cfg.grasp, cfg.handle.round_ratio)


def test_a_horizontal_bar_on_a_side_door_is_grasped_nearest_its_free_edge():
    e, grasps = bar_episode(2.0)
    best = e._by_lever(grasps)[0]
    ys = [g.position[1] for g in grasps if g.label.startswith("z-closing")]
    assert best.label.startswith("z-closing") and best.position[1] == pytest.approx(min(ys))
    assert O.radius_from_hinge(best.position, e.hinge) > O.radius_from_hinge(e.handle.centroid, e.hinge) + 0.04
    e0, grasps0 = bar_episode(0.0)  # off: the seed's ranking, the middle first
    assert e0._by_lever(grasps0)[0].position[1] == pytest.approx(e0.handle.centroid[1], abs=1e-3)


def test_fingers_closing_on_past_the_part_do_not_slow_the_pace_further():
    """The pace follows where the fingers settled (the part's width): a 29 mm grip closing to 14 mm
    as it slipped read as a 14 mm part, and its door was let go for a push that could not reach."""
    cfg = door_cfg(pinch_full_width_m=0.02)
    board, swing = swing_on_board(cfg, 0.054)
    settle(board, swing, 0.029)
    board.set(FINGER_WIDTH, 0.014)
    swing.observe()
    assert swing.squeeze == 1.0 and swing.pace() == pytest.approx((swing.speed_rad_s, swing.lead_rad))

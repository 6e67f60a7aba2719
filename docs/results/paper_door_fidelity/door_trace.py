"""Per-step trace of the door policy on one episode: tree node, true and estimated door angle, base pose,
TCP, finger opening, finger-door contacts. Privileged state is read for the log only (diagnostic, not a policy).
Usage: PYTHONPATH=. python docs/results/paper_door_fidelity/door_trace.py --objects ../shared/partnet-dev/door --model 7263 --level 1 [--config paper|FILE.yaml] [--steps 600] [--json out.json]
"""
import argparse, json, sys, time
import numpy as np
import gymnasium as gym
import az_manipulator  # noqa
from az_manipulator.evaluation.envs import make_env
from az_manipulator.policies.cabinet import OpenCabinetDoorPolicy
from az_manipulator.policies.cabinet.behaviours import TCP, Q, FINGER_WIDTH
from az_manipulator.sim.single import only

ap = argparse.ArgumentParser()
ap.add_argument("--objects", default="procedural")
ap.add_argument("--split", default="test")
ap.add_argument("--level", type=int, default=0)
ap.add_argument("--model", default=None)
ap.add_argument("--config", default="paper")
ap.add_argument("--steps", type=int, default=None, help="override episode limit (diagnostic only)")
ap.add_argument("--every", type=int, default=5)
ap.add_argument("--json", default=None)
a = ap.parse_args()

env = make_env("OpenCabinetDoor-v0", a.split, "pointcloud", None, False, objects=a.objects)
if a.steps:
    env = env.unwrapped  # no TimeLimit wrapper: we stop ourselves
obs, info = env.reset(seed=a.level, options={"model_id": a.model} if a.model else None)
u = env.unwrapped
pol = OpenCabinetDoorPolicy("OpenCabinetDoor-v0", config=a.config)
pol.reset()
lo, hi = u.target_limits
j = u.target_joint
jp = j.get_global_pose()
print(f"model {u.model_id} level {a.level} target {u.target_link.name} limits {lo:.3f}..{hi:.3f} "
      f"need {lo+0.9*(hi-lo):.3f} rad; hinge(world) {np.round(jp.p,3)}; friction {j.get_friction() if hasattr(j,'get_friction') else '?'} "
      f"damping {j.damping if hasattr(j,'damping') else '?'}")
robot_names = None
rows, best, state = [], 0.0, None
limit = a.steps or 200
for t in range(limit):
    act = pol.act(obs)
    obs, r, term, trunc, info = env.step(act)
    frac = float(np.asarray(info["open_fraction"]).reshape(-1)[0]); best = max(best, frac)
    q = pol.board.get(Q); X = pol.board.get(TCP)
    e = pol.episode
    # finger/target contacts
    nc = 0; imp = 0.0
    for c in u.scene.px.get_contacts():
        names = {c.bodies[0].entity.name, c.bodies[1].entity.name}
        tl = u.target_link._objs[0].entity.name if hasattr(u.target_link, '_objs') else None
        if any('finger' in n or 'hand' in n for n in names) and tl in names:
            nc += 1; imp += float(np.linalg.norm(sum(p.impulse for p in c.points)))
    st = pol.behavior_state.split(' > ')[-1] if pol.behavior_state else None
    row = dict(t=t+1, frac=round(frac,3), qpos=round(frac*(hi-lo)+lo,3), est=None if e.progress is None else round(e.progress,3),
               node=st, base=[round(float(v),3) for v in q[:3]], tcp=[round(float(v),3) for v in X[:3,3]],
               fw=round(float(pol.board.get(FINGER_WIDTH)),4), contacts=nc, impulse=round(imp,3))
    rows.append(row)
    if st != state or (t+1) % a.every == 0:
        print(json.dumps(row), ("  <-- " + st) if st != state else "", flush=True)
        state = st
    done = bool(np.asarray(info["success"]).reshape(-1)[0])
    if done or (not a.steps and (term or trunc)):
        break
h = pol.episode.hinge
print("hinge estimate:", h, " handle centroid:", None if pol.episode.handle is None else np.round(pol.episode.handle.centroid,3))
print(f"RESULT model {u.model_id} level {a.level} success {done} steps {t+1} best_frac {best:.3f} final_frac {frac:.3f} "
      f"node {pol.behavior_state} | failure {pol.failure_reason}")
if a.json:
    json.dump(dict(rows=rows, best=best, success=done, state=pol.behavior_state, failure=pol.failure_reason), open(a.json, "w"))

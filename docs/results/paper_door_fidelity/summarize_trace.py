"""Summarise door_trace.py JSON files: best opening, swing and push segments, end node."""
import json, sys, glob, os
def segs(rows):
    out=[]; cur=None
    for r in rows:
        if cur is None or r['node']!=cur[0]:
            if cur: out.append(cur)
            cur=[r['node'], r['t'], r['t'], r['qpos'], r['qpos']]
        else:
            cur[2]=r['t']; cur[4]=r['qpos']
    out.append(cur); return out
for f in sys.argv[1:]:
    d=json.load(open(f)); rows=d['rows']
    name=os.path.basename(f)[:-5]
    best=max(r['frac'] for r in rows); tbest=max(rows,key=lambda r:r['frac'])['t']
    qmax=max(r['qpos'] for r in rows)
    sw=[s for s in segs(rows) if s[0]=='SwingOpen']
    pry=[s for s in segs(rows) if s[0] in ('PushDoorPry','PushDoor')]
    first=sw[0][1] if sw else None
    swings=' '.join(f"[{s[1]}-{s[2]}: {s[3]:.2f}->{s[4]:.2f}]" for s in sw)
    prys=' '.join(f"[{s[1]}-{s[2]}: {s[3]:.2f}->{s[4]:.2f}]" for s in pry)
    print(f"{name}: best {best:.3f} ({qmax:.2f} rad) at t{tbest}; first swing t{first}; swings {swings}; push {prys or '-'}; end {d['state'].split(' > ')[-1]} | {d['failure']}")

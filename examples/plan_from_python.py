"""Plan around one radar from Python, check the plan's exposure independently, draw it.

Run from any folder: ``python examples/plan_from_python.py``; it writes ``plan_from_python.png`` there.
"""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from rosefly import guidance as g

radar = g.Radar(east=0.0, north=0.0)                            # exposure rate power / r^4, r in metres
start, goal = (10000.0, 0.0), (7071.07, 7071.07)                # 10 km from the radar, 45 deg apart
free = g.plan(start, goal, [radar])                             # the closed form (Theorem 3.3.1)
tight = g.plan(start, goal, [radar], length=17198.0)            # an exact length (an arrival time)

for p in (free, tight):
    check = g.path_exposure(p.path, [radar])                    # the independent evaluator
    print(f"{p.method:12s} cost {p.cost:.4e} m^-3  length {p.length:8.1f} m  evaluator {check:.4e}")
    assert abs(check - p.cost) <= 1e-6 * p.cost

fig, ax = plt.subplots(figsize=(5, 5))
ax.plot(*zip(*free.path), label=f"{free.method}, {free.length / 1e3:.2f} km")
ax.plot(*zip(*tight.path), label=f"{tight.method}, {tight.length / 1e3:.2f} km")
ax.plot(0.0, 0.0, "r^", label="radar")
ax.set_aspect("equal")
ax.set_xlabel("east, m")
ax.set_ylabel("north, m")
ax.legend()
fig.savefig("plan_from_python.png", dpi=80)
print("wrote plan_from_python.png")

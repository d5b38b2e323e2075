#!/usr/bin/env python3
"""natmo's law driving a plant you own: a planar two-link arm integrated here,
in Python, by semi-implicit Euler from its mass matrix, Coriolis and gravity
terms (as your simulator would step its own model), while the scene changes
under the law: a ball moves past the arm's path, and halfway the goal moves.

    PYTHONPATH=build/python /usr/bin/python3 examples/own_plant.py

Prints the arm's tip at a few times and exits 0 when it ends at the second
goal, 1 otherwise. Values are SI (m, rad, N m, s).
"""
import sys

import numpy as np

import natmo

TASK = """use robot planar2r

scene table {
  sphere ball at [1.9, 0.9, 0] radius 10 cm
}

task reach {
  scene table
  start q [0, 0.3]
  goal tip at [1.2, 0.9, 0] stiffness 100
  avoid scene influence 20 cm gain 0.02
  damping 12
  gravity compensate
}
"""


def main():
    program = natmo.compile(TASK, name="own_plant.natmo")
    law = program.law()
    model = program.model
    q, qd = program.start(), np.zeros(model.dof)
    dt, steps = 1e-3, 10000
    second_goal = np.array([0.6, 1.3, 0.0])
    for k in range(steps):
        t = k * dt
        # The ball moves down along y for 2 s, as a tracker would report it.
        law.set_object_pose("ball", [1.9, 0.9 - 0.1 * min(t, 2.0), 0.0])
        if k == steps // 2:
            law.set_goal("goal_tip", second_goal)
        tau = law.torque(q, qd)
        # The plant: M qdd = tau - C qd - g, stepped by semi-implicit Euler.
        qdd = np.linalg.solve(model.mass_matrix(q),
                              tau - model.coriolis(q, qd) - model.gravity(q))
        qd = qd + dt * qdd
        q = q + dt * qd
        if k % 1000 == 0:
            tip = model.tip_pose(q)[:3, 3]
            print(f"t = {t:3.1f} s  tip = ({tip[0]:.3f}, {tip[1]:.3f}) m")
    error = np.linalg.norm(model.tip_pose(q)[:3, 3] - second_goal)
    print(f"final error {error * 1000:.2f} mm")
    return 0 if error < 1e-3 else 1


if __name__ == "__main__":
    sys.exit(main())

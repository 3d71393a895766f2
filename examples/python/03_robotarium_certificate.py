"""A Robotarium-style script with safeform's barrier certificate swapped in: eight robots drive
to goal points with a proportional controller, as the Robotarium's examples do, and the
certificate keeps every pair apart on the way.

    PYTHONPATH=build/release/python /usr/bin/python3 examples/python/03_robotarium_certificate.py

The robots are single integrators here, stepped at the Robotarium's 0.033 s; on the Robotarium
the same function takes `x = r.get_poses()` and its result goes through the si-to-uni mapping.
"""

import numpy as np

import safeform.robotarium

n, dt_s = 8, 0.033
rng = np.random.default_rng(3)


def spread(count: int) -> np.ndarray:
    """`count` points in the Robotarium's arena, at least 0.3 m apart, as a 2×N array [m]."""
    points: list = []
    while len(points) < count:
        p = rng.uniform([-1.4, -0.8], [1.4, 0.8])
        if all(np.linalg.norm(p - q) > 0.3 for q in points):
            points.append(p)
    return np.array(points).T


def drive(starts: np.ndarray, goals: np.ndarray, certificate=None) -> tuple:
    """Steps the script until every robot is within 0.05 m of its goal (at most 3000 steps);
    returns (steps, closest centre distance [m])."""
    x = starts.copy()
    closest = np.inf
    for k in range(3000):
        dxi = 1.0 * (goals - x)  # the script's own velocities, blind to the other robots
        if certificate is None:  # the Robotarium's actuator limit only
            dxi *= np.minimum(1.0, 0.2 / np.maximum(np.linalg.norm(dxi, axis=0), 1e-12))
        else:
            dxi = certificate(dxi, x)  # the one line that makes them safe
        x = x + dt_s * dxi
        closest = min(closest, min(np.linalg.norm(x[:, i] - x[:, j])
                                   for i in range(n) for j in range(i)))
        if np.linalg.norm(goals - x, axis=0).max() < 0.05:
            break
    return k + 1, closest


starts, goals = spread(n), spread(n)
si_barrier_cert = safeform.robotarium.barrier_certificate()  # was create_single_integrator_barrier_certificate()
steps, closest = drive(starts, goals, si_barrier_cert)
print(f"{n} robots at their goals (within 0.05 m) after {steps} steps of {dt_s} s; closest "
      f"centres {closest:.3f} m apart (safety radius 0.17 m)")
steps, closest = drive(starts, goals)
print(f"without the certificate: {steps} steps, closest centres {closest:.3f} m apart")

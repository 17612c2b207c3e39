"""A hand-made controller for ``cartpole/swingup``: the yardstick a learner is measured by.

    python benchmarks/cartpole_controller.py

Energy pumping far from upright (push along the pole's swing while its energy is short of
upright's, the cart pulled back to the centre), and within 0.4 rad of upright the discrete
LQR of the linearised plant for the task's own Q and P.  Prints the return and whether the
pole is held within 0.2 rad for the last second, for a few pumping gains.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as la
from scipy.signal import cont2discrete

import envs
from envs import cartpole

# The plant's constants (models/cartpole.xml): cart M, pole m, centre of mass L, inertia I.
M, m, L, INERTIA, G, B_X, GEAR = 1.0, 0.1, 0.5, 0.1 / 12, 9.81, 0.1, 10.0


def lqr_gain() -> np.ndarray:
    """K of u = -K x for x = (position, angle, velocity, angular velocity) near upright."""
    mass = np.array([[M + m, m * L], [m * L, m * L * L + INERTIA]])
    inverse = np.linalg.inv(mass)
    a = np.zeros((4, 4))
    a[0, 2] = a[1, 3] = 1.0
    a[2:, :] = inverse @ np.array([[0, 0, -B_X, 0], [0, m * G * L, 0, 0]])
    b = np.zeros((4, 1))
    b[2:, 0] = inverse @ np.array([GEAR, 0.0])
    ad, bd, *_ = cont2discrete((a, b, np.eye(4), 0), cartpole.CONTROL_TIMESTEP)
    q, r = np.diag(cartpole.STATE_WEIGHTS), np.array([[cartpole.INPUT_WEIGHT]])
    p = la.solve_discrete_are(ad, bd, q, r)
    return np.linalg.solve(r + bd.T @ p @ bd, bd.T @ p @ ad)


def main() -> None:
    env = envs.load("cartpole", "swingup")
    gain = lqr_gain()
    for pumping in (0.5, 1.0, 2.0, 4.0, 8.0):
        timestep, total, angles = env.reset(), 0.0, []
        while not timestep.last():
            x = envs.flatten_observation(timestep.observation)
            angle, spin = x[1], x[3]
            energy = 0.5 * (m * L * L + INERTIA) * spin**2 + m * G * L * (np.cos(angle) - 1)
            if abs(angle) < 0.4:
                u = -float((gain @ x)[0])
            else:
                u = pumping * energy * np.sign(spin * np.cos(angle)) - 0.2 * x[0] - 0.2 * x[2]
            timestep = env.step(np.array([np.clip(u, -1.0, 1.0)]))
            total += timestep.reward
            angles.append(abs(timestep.observation["angle"][0]))
        held = max(angles[-20:]) < 0.2
        print(f"pumping gain {pumping}: return {total:.1f}, {'holds' if held else 'does not hold'}")


if __name__ == "__main__":
    main()

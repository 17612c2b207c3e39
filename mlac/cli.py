"""The ``mlac`` command line: ``mlac demo``, ``mlac bench``."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence


def _demo(args: argparse.Namespace) -> int:
    """Runs one swing-up episode under a hand-made energy-pumping controller."""
    import numpy as np

    import envs

    env = envs.load("pendulum", args.task)
    ts = env.reset()
    total, steps = 0.0, 0
    while not ts.last():
        angle, velocity = ts.observation["angle"][0], ts.observation["velocity"][0]
        # Energy relative to resting upright: J w^2 / 2 + m g l (cos(phi) - 1).
        energy = 0.5 * 1.91e-4 * velocity**2 + 0.055 * 9.81 * 0.042 * (np.cos(angle) - 1.0)
        if abs(angle) < 0.5:  # near upright: a PD balancing law
            u = -(10.0 * angle + 0.5 * velocity)
        elif energy < 0:  # pump energy: push along the velocity
            u = 3.0 if velocity >= 0 else -3.0
        else:
            u = 0.0
        ts = env.step(np.array([u]))
        total += ts.reward
        steps += 1
    print(
        f"pendulum/{args.task}: {steps} steps of {env.control_timestep():.3f} s, "
        f"return {total:.1f} (doing nothing scores -4934.8), final angle "
        f"{ts.observation['angle'][0]:+.3f} rad"
    )
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``mlac`` command."""
    parser = argparse.ArgumentParser(
        prog="mlac", description="Model-learning actor-critic RL on MuJoCo plants."
    )
    sub = parser.add_subparsers(dest="command", required=True)
    demo = sub.add_parser("demo", help="run one episode of a hand-made swing-up controller")
    demo.add_argument("--task", default="swingup", choices=["swingup", "balance"])
    demo.set_defaults(func=_demo)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``mlac`` console script."""
    args = build_parser().parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())

"""Published returns of deep RL on the suite's low-dimensional tasks: the levels to beat.

Transcribed from ``docs/suite-100k.md`` (the results CSVs of the TD-MPC2 repository,
nicklashansen/tdmpc2, ``results/``): the mean episode return over 3 seeds at 100k and 500k
**environment steps**, state observations, on the suite's 0-1000 scale.  Three seeds decide
little: they are reference levels, not distributions.  There is no point_mass task in them.
"""

from __future__ import annotations

__all__ = ["METHODS", "PUBLISHED", "best_100k", "level"]

#: The published methods, in the table's order.
METHODS = ("TD-MPC2", "SAC", "DreamerV3", "TD-MPC")

#: Task -> method -> (return at 100k steps, return at 500k steps).
PUBLISHED: dict[str, dict[str, tuple[float, float]]] = {
    "dm_control:pendulum/swingup": {
        "TD-MPC2": (724.0, 841.7),
        "SAC": (96.0, 408.4),
        "DreamerV3": (699.3, 739.9),
        "TD-MPC": (416.4, 584.9),
    },
    "dm_control:cartpole/balance": {
        "TD-MPC2": (997.8, 993.9),
        "SAC": (998.7, 984.1),
        "DreamerV3": (912.6, 955.2),
        "TD-MPC": (986.7, 999.3),
    },
    "dm_control:cartpole/balance_sparse": {
        "TD-MPC2": (1000.0, 1000.0),
        "SAC": (808.3, 1000.0),
        "DreamerV3": (970.6, 967.3),
        "TD-MPC": (819.2, 1000.0),
    },
    "dm_control:cartpole/swingup": {
        "TD-MPC2": (839.4, 876.1),
        "SAC": (835.0, 834.6),
        "DreamerV3": (676.7, 788.8),
        "TD-MPC": (863.1, 876.3),
    },
    "dm_control:cartpole/swingup_sparse": {
        "TD-MPC2": (0.3, 844.8),
        "SAC": (0.4, 530.8),
        "DreamerV3": (315.3, 773.4),
        "TD-MPC": (1.2, 558.4),
    },
    "dm_control:acrobot/swingup": {
        "TD-MPC2": (179.1, 361.1),
        "SAC": (7.7, 1.9),
        "DreamerV3": (101.3, 321.9),
        "TD-MPC": (69.2, 222.8),
    },
    "dm_control:reacher/easy": {
        "TD-MPC2": (936.9, 919.4),
        "SAC": (540.4, 918.3),
        "DreamerV3": (872.1, 940.1),
        "TD-MPC": (832.2, 987.0),
    },
    "dm_control:reacher/hard": {
        "TD-MPC2": (414.2, 913.7),
        "SAC": (161.3, 516.9),
        "DreamerV3": (813.3, 855.8),
        "TD-MPC": (803.6, 961.7),
    },
    "dm_control:ball_in_cup/catch": {
        "TD-MPC2": (981.2, 984.7),
        "SAC": (958.1, 977.7),
        "DreamerV3": (870.5, 957.5),
        "TD-MPC": (980.9, 983.9),
    },
    "dm_control:finger/spin": {
        "TD-MPC2": (947.5, 984.6),
        "SAC": (762.4, 872.8),
        "DreamerV3": (328.3, 751.5),
        "TD-MPC": (880.4, 714.2),
    },
    "dm_control:finger/turn_easy": {
        "TD-MPC2": (488.0, 854.7),
        "SAC": (386.4, 312.4),
        "DreamerV3": (228.3, 913.9),
        "TD-MPC": (324.1, 904.3),
    },
}


def level(task: str, method: str, steps: int = 100_000) -> float | None:
    """A method's published return on a task at 100k or 500k steps, else None."""
    found = PUBLISHED.get(task, {}).get(method)
    if found is None or steps not in (100_000, 500_000):
        return None
    return found[0] if steps == 100_000 else found[1]


def best_100k(task: str) -> float | None:
    """The best published return at 100k steps on a task, else None."""
    found = PUBLISHED.get(task)
    return max(v[0] for v in found.values()) if found else None

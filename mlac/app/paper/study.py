"""Table I's study: its configurations, the thresholds of its findings, its figures."""

from __future__ import annotations

from mlac import registry

#: The paper's task (Section V): the DC-motor pendulum's swing-up.
ENV = "pendulum/swingup"
#: The paper's algorithms, approximators and tunings: Table I.  Literal names: an algorithm
#: registered later does not enter the paper's study.
ALGORITHMS = ("sac", "mlac", "rmac")
APPROXIMATORS = ("rbf", "llr")
TUNINGS = ("quick", "best")
#: (algorithm, approximator) in the order of the study's configurations.
COMBINATIONS = tuple((algo, approx) for algo in ALGORITHMS for approx in APPROXIMATORS)
#: The twelve configurations by name, ``<tuning>_<algo>_<approx>``.
CONFIGURATIONS = tuple(f"{t}_{a}_{x}" for t in TUNINGS for a, x in COMBINATIONS)
#: The paper's future work (Section VI), measured by the same protocol beside Table I
#: (``mlac reproduce --future-work``): the mixed approximators -- RBF actor (or reference
#: model) and critic with an LLR process model, the paper's suggestion, and the reverse mix
#: as a control -- for MLAC and RMAC, and RMAC -> MLAC switching (``mlac.agents.switch``),
#: each in both tunings.
FUTURE_COMBINATIONS = (
    ("mlac", "rbf+llr"),
    ("mlac", "llr+rbf"),
    ("rmac", "rbf+llr"),
    ("rmac", "llr+rbf"),
    ("switch", "llr"),
)
#: Best MLAC-LLR tuned for the final return (issue 22's tuning) and its best trial's values.
_MLAC_LLR_TUNED = (
    "pendulum-mlac-llr-best",
    {
        "actor.learning_rate": 0.08111949384209204,
        "actor.neighbours": 28,
        "actor.memory_size": 4011,
        "agent.gamma": 0.9770179213203393,
        "agent.exploration.sigma": 0.6876742782427666,
        "critic.learning_rate": 0.5360850145940981,
        "critic.neighbours": 13,
        "critic.lam": 0.5656079219244003,
    },
)
#: Configurations of the study tuned by ``mlac tune``, each beside its preset as
#: ``<name>@tuned``: configuration -> (the committed tuning in ``runs/tuning/``, the best
#: trial's values, its ``best.toml`` without the tuning's episodes: the study runs 600).
#: The paper's method tuned every configuration, so F1 judges the paper's suggested mix, RBF
#: actor (or reference model) and critic with an LLR process model, tuned for each tuning's
#: criterion (quick: the first 50 episodes' mean, best: the last 50's; the space beside each,
#: ``runs/tuning/pendulum-<algo>-rbf+llr.toml``); the reverse mixes (the controls) tuned
#: quick the same way.  RMAC's suggested mix tuned best showed no gain on fresh seeds
#: (``runs/tuning/pendulum-rmac-rbf+llr-best``), so it has no entry.  Best MLAC-LLR tuned
#: for the final return (issue 22's tuning, searched on seeds 0-4 of these 30), and
#: switching to it (the switch's shared critic, discount and exploration take its values
#: too, so its RMAC phase changes): measured after F2, beside it, not in its place.
TUNED: dict[str, tuple[str, dict[str, object]]] = {
    "quick_mlac_rbf+llr": (
        "pendulum-mlac-rbf+llr-quick",
        {
            "actor.learning_rate": 0.2532417050584347,
            "actor.centres": (10, 20),
            "actor.isect": 0.7,
            "agent.zero_gradient_near_bounds": True,
            "critic.learning_rate": 0.3848118278738477,
            "critic.centres": (10, 10),
            "critic.isect": 0.5,
            "process.memory_size": 452,
            "process.neighbours": 9,
        },
    ),
    "best_mlac_rbf+llr": (
        "pendulum-mlac-rbf+llr-best",
        {
            "actor.learning_rate": 0.0926220546240629,
            "actor.centres": (10, 15),
            "actor.isect": 0.7,
            "agent.zero_gradient_near_bounds": True,
            "critic.learning_rate": 0.24469481237022225,
            "critic.centres": (10, 10),
            "critic.isect": 0.5,
            "process.memory_size": 473,
            "process.neighbours": 14,
        },
    ),
    "quick_rmac_rbf+llr": (
        "pendulum-rmac-rbf+llr-quick",
        {
            "critic.learning_rate": 0.5846168400693642,
            "critic.centres": (15, 10),
            "critic.isect": 0.5,
            "process.memory_size": 97,
            "process.neighbours": 12,
            "reference.learning_rate": 0.9732749882574088,
            "reference.centres": (10, 10),
            "reference.isect": 0.7,
        },
    ),
    "quick_mlac_llr+rbf": (
        "pendulum-mlac-llr+rbf-quick",
        {
            "actor.learning_rate": 0.16426169822060613,
            "actor.neighbours": 32,
            "agent.zero_gradient_near_bounds": False,
            "critic.learning_rate": 0.2332659104366814,
            "critic.neighbours": 25,
            "process.learning_rate": 0.8364990549793626,
            "process.centres": (15, 10, 5),
            "process.isect": 0.5,
        },
    ),
    "quick_rmac_llr+rbf": (
        "pendulum-rmac-llr+rbf-quick",
        {
            "critic.learning_rate": 0.29218825584436314,
            "critic.neighbours": 28,
            "process.learning_rate": 0.9028231283755656,
            "process.centres": (15, 10, 10),
            "process.isect": 0.7,
            "reference.learning_rate": 0.3821844861620206,
            "reference.neighbours": 22,
        },
    ),
    "best_mlac_llr": _MLAC_LLR_TUNED,
    "best_switch_llr": _MLAC_LLR_TUNED,  # switching to the tuned MLAC-LLR
}
#: Variants of a future-work configuration by name, ``<name>@<variant>``: (the fields they
#: set, their label).  Switching's control (a fixed switching episode, the end of the
#: first-50 window) and its alternative start (the actor from zero at the switch); each
#: tuned configuration (``TUNED``) beside its preset.
VARIANTS: dict[str, tuple[dict[str, object], str]] = {
    "best_switch_llr@fixed50": (
        {"agent.switch_rule": "episode", "agent.switch_episode": 50},
        "switch at episode 50",
    ),
    "best_switch_llr@zero": ({"agent.actor_start": "zero"}, "actor from zero"),
    **{f"{base}@tuned": (fields, "tuned") for base, (_, fields) in TUNED.items()},
}
#: The future work's configurations by name: each combination in both tunings, then the
#: variants.
FUTURE_CONFIGURATIONS = tuple(f"{t}_{a}_{x}" for t in TUNINGS for a, x in FUTURE_COMBINATIONS) + (
    tuple(VARIANTS)
)

#: The paper's protocol: experiments per configuration and episodes per experiment.
EXPERIMENTS, EPISODES = 30, 600

#: A difference of returns the paper calls "much" (and the bound of "slightly").
MUCH = 200.0
#: F2's margins (issue 23's targets): switching's first 50 at most this much below quick
#: RMAC-LLR's, and its last 50 not shown to lie more than ``END_MARGIN`` below best
#: MLAC-LLR's; and the mean final greedy return it aims at.
START_MARGIN, END_MARGIN, SWITCH_FINAL_AIM = 100.0, 20.0, -820.0
#: A finished experiment whose last-50 mean is below this failed: the swing-up's own level
#: (``envs.pendulum.FAILURE_LEVELS``, the same number: tested), which its yardsticks give
#: (``mlac.app.yardsticks``); written out here so that the CLI loads no MuJoCo to read it.
FAIL_LEVEL = -1500.0
#: A return of -1000: swung up and balancing (``envs.pendulum.SUCCESS_LEVELS``).
SWUNG_UP = -1000.0
#: One 3 s episode in minutes, the x unit of the paper's figures.
EPISODE_MINUTES = 0.05

#: Relative cost per step of an approximator in the study, measured with ``mlac bench``
#: (with the algorithm's ``cost``: the slow experiments start first).
APPROXIMATOR_COST = {"rbf": 1.0, "llr": 1.2}

TUNING_TEXT = {
    "quick": "tuned for quick initial learning",
    "best": "tuned for best final performance",
}
#: The future work's figures: name -> (its title, the configurations it shows): F1's mixes
#: beside MLAC-RBF and MLAC-LLR, F2's switching beside quick RMAC-LLR and best MLAC-LLR.
FUTURE_FIGURES = {
    "fig3a": (
        "mixed approximators (MLAC), tuned for best final performance",
        (
            "best_mlac_rbf",
            "best_mlac_llr",
            "best_mlac_rbf+llr",
            *(n for n in VARIANTS if n.startswith("best_mlac_rbf+llr@")),
            "best_mlac_llr+rbf",
        ),
    ),
    "fig3b": (
        "RMAC→MLAC switching",
        (
            "quick_rmac_llr",
            "best_mlac_llr",
            *(n for n in VARIANTS if n.startswith("best_mlac_llr@")),
            "best_switch_llr",
            *(n for n in VARIANTS if n.startswith("best_switch_llr@")),
        ),
    ),
}
#: The paper's figures: name -> (tuning, what it shows: "all", "first50" or "last50").
FIGURES = {
    "fig1a": ("quick", "all"),
    "fig1b": ("quick", "first50"),
    "fig2a": ("best", "all"),
    "fig2b": ("best", "last50"),
}


def name(tuning: str, algo: str, approx: str) -> str:
    """A configuration's name in the study: ``<tuning>_<algo>_<approx>``."""
    return f"{tuning}_{algo}_{approx}"


def parse(configuration: str) -> tuple[str, str, str]:
    """(tuning, algorithm, approximator) of a configuration's name (a variant's,
    ``<name>@<variant>``, is its configuration's)."""
    tuning, algo, approx = configuration.partition("@")[0].split("_")
    return tuning, algo, approx


def variant_fields(configuration: str) -> dict[str, object]:
    """The fields a variant's name sets (``VARIANTS``); none for a plain name."""
    return dict(VARIANTS[configuration][0]) if "@" in configuration else {}


def label(algo: str, approx: str) -> str:
    """E.g. "MLAC-LLR", or "MLAC-RBF+LLR" for a mixed approximator: the registry's labels."""
    return f"{registry.algorithm(algo).label}-{registry.approx_label(approx)}"


def label_of(configuration: str) -> str:
    """The label of a configuration's name: "quick_mlac_llr" -> "MLAC-LLR"; a variant's
    with its own in brackets: "RMAC→MLAC-LLR (switch at episode 50)"."""
    text = label(*parse(configuration)[1:])
    return f"{text} ({VARIANTS[configuration][1]})" if "@" in configuration else text


def names(tunings=TUNINGS, combinations=COMBINATIONS) -> list[str]:
    """The study's configuration names for ``tunings``."""
    return [name(t, a, x) for t in tunings for a, x in combinations]


def configurations(tunings=TUNINGS) -> dict:
    """Table I's configurations by name (``mlac.config.preset``), unresolved."""
    from mlac import config as cfg

    return {name(t, a, x): cfg.preset(a, x, t) for t in tunings for a, x in COMBINATIONS}


# ------------------------------------------------------- the failure modes of runs/paper/NOTES.md

#: RMAC-LLR's greedy final episode under the library's first schedule
#: (``benchmarks/failure_modes.py``): the configuration and, per tuning, the seeds whose
#: greedy final episode failed in that study (final < -1500 or far below its learning
#: episodes 550-599).
RMAC_GREEDY = ("rmac", "llr")
RMAC_GREEDY_SEEDS = {"best": [9, 4], "quick": [17]}
#: Best MLAC-RBF's trap: the configuration, its tuning, and a seed that never leaves the trap
#: (last 50 about -4300) and one that never enters it.
MLAC_TRAP = ("mlac", "rbf")
MLAC_TRAP_TUNING = "best"
MLAC_TRAP_SEEDS = [4, 12]
#: The stretches of episodes the MLAC-RBF analysis reports on.
MLAC_TRAP_STRETCHES = [(0, 50), (50, 200), (200, 400), (400, 599)]

"""Configuration: Table I presets, dotted names, TOML files, round trips and clear errors."""

import pytest

from mlac import config as cfg


@pytest.mark.parametrize("tuning", cfg.TUNINGS)
@pytest.mark.parametrize("algo", cfg.ALGORITHMS)
@pytest.mark.parametrize("approx", cfg.APPROXIMATORS)
def test_presets_round_trip(algo, approx, tuning):
    preset = cfg.preset(algo, approx, tuning)
    assert preset.algo == algo and preset.critic.kind == approx
    assert cfg.from_dict(cfg.to_dict(preset)) == preset


@pytest.mark.parametrize("algo", ["sac", "mlac", "rmac"])
def test_a_configuration_holds_only_its_algorithms_settings_and_roles(algo):
    preset = cfg.preset(algo, "llr")
    data = cfg.to_dict(preset)
    roles = {"sac": ["critic", "actor"], "mlac": ["critic", "actor", "process"]}
    assert [r for r in ("critic", "actor", "process", "reference") if r in data] == roles.get(
        algo, ["critic", "process", "reference"]
    )
    assert type(preset.agent).__name__ == f"{algo.upper()}Config"
    other = {"sac": "agent.inverse", "mlac": "agent.reference_error", "rmac": "agent.gradient"}
    with pytest.raises(cfg.ConfigError, match="unknown configuration field"):
        cfg.set_field(preset, other[algo], "code")
    missing = {"sac": "process", "mlac": "reference", "rmac": "actor"}[algo]
    with pytest.raises(cfg.ConfigError, match=f"{algo.upper()} has no {missing}; its roles"):
        cfg.set_field(preset, f"{missing}.learning_rate", 0.1)


def test_the_switching_agent_has_rmacs_and_mlacs_settings_and_roles():
    preset = cfg.preset("switch", "llr")
    data = cfg.to_dict(preset)
    assert [r for r in ("critic", "actor", "process", "reference") if r in data] == [
        "critic", "actor", "process", "reference",
    ]  # fmt: skip
    for name in ("agent.inverse", "agent.gradient", "agent.switch_rule"):
        assert name in cfg.field_names(preset)
    with pytest.raises(cfg.ConfigError, match="switch_rule"):
        cfg.set_field(preset, "agent.switch_rule", "never")


@pytest.mark.parametrize(
    ("old", "new", "algo"),
    [
        ("agent.mlac_gradient", "agent.gradient", "mlac"),
        ("agent.mlac_gradient_at", "agent.gradient_at", "mlac"),
        ("agent.rmac_reference", "agent.reference_error", "rmac"),
        ("agent.rmac_inverse", "agent.inverse", "rmac"),
        ("agent.algo", "algo", "sac"),
    ],
)
def test_old_names_point_to_the_new_ones(old, new, algo):
    with pytest.raises(cfg.ConfigError, match=f"'{old}' is now '{new}'"):
        cfg.set_field(cfg.preset(algo, "llr"), old, "x")


def test_old_names_of_another_algorithm_are_to_be_removed_and_all_are_named_at_once():
    data = {"agent": {"mlac_gradient": "eq3", "rmac_inverse": "code"}}
    with pytest.raises(cfg.ConfigError) as error:
        cfg.from_dict(data, cfg.preset("sac", "rbf"))
    message = str(error.value)
    assert "'agent.mlac_gradient' is an MLAC setting (now 'agent.gradient')" in message
    assert "'agent.rmac_inverse' is an RMAC setting" in message and "remove it" in message


def test_configurations_of_an_earlier_version_are_upgraded_for_loading():
    old = {
        "domain": "pendulum",
        "episodes": 7,
        "agent": {
            "algo": "mlac",
            "gamma": 0.9,
            "update_order": "code",
            "mlac_gradient": "eq3",
            "mlac_gradient_at": "selected",
            "zero_gradient_near_bounds": "rbf",
            "rmac_inverse": "code",
            "rmac_reference": "stale",
        },
        "critic": {"kind": "rbf", "centres": [5, 5]},
        "actor": {"kind": "rbf", "centres": [5, 5]},
        "process": {"kind": "rbf", "centres": [5, 5, 5]},
        "reference": {"kind": "rbf", "centres": [5, 5]},
    }
    config = cfg.from_dict(cfg.upgrade(old))
    assert config.algo == "mlac" and config.reference is None and config.episodes == 7
    agent = config.agent
    assert (agent.gamma, agent.update_order, agent.gradient, agent.gradient_at) == (
        0.9,
        "code",
        "eq3",
        "selected",
    )
    assert agent.zero_gradient_near_bounds  # "rbf" with an RBF process model
    old["process"]["kind"] = "llr"
    old["process"].pop("centres")
    assert not cfg.from_dict(cfg.upgrade(old)).agent.zero_gradient_near_bounds
    current = cfg.to_dict(cfg.preset("rmac", "llr"))
    assert cfg.upgrade(current) == current


@pytest.mark.parametrize("algo", ["sac", "rmac"])
def test_an_inconsistent_configuration_cannot_be_built(algo):
    with pytest.raises(cfg.ConfigError, match=rf"config.blank\('{algo}'\)"):
        cfg.ExperimentConfig(algo=algo)
    assert cfg.blank(algo).roles == cfg.ROLES[algo]


def test_the_zeroing_rule_is_a_switch_the_preset_sets():
    assert cfg.preset("mlac", "rbf").agent.zero_gradient_near_bounds
    assert not cfg.preset("mlac", "llr").agent.zero_gradient_near_bounds
    with pytest.raises(cfg.ConfigError, match="it is a switch now"):
        cfg.set_field(cfg.preset("mlac", "llr"), "agent.zero_gradient_near_bounds", "always")


@pytest.mark.parametrize("tuning", cfg.TUNINGS)
@pytest.mark.parametrize("algo", ["mlac", "rmac"])
def test_a_mixed_approximator_takes_each_role_from_its_own_row_of_table_i(algo, tuning):
    """Section VI's "RBFs for the actor and critic and LLR for the process model", and the
    reverse: each part carried over from its own row, unchanged."""
    rbf, llr = cfg.preset(algo, "rbf", tuning), cfg.preset(algo, "llr", tuning)
    policy = "actor" if algo == "mlac" else "reference"
    for mix, (first, second) in {"rbf+llr": (rbf, llr), "llr+rbf": (llr, rbf)}.items():
        mixed = cfg.preset(algo, mix, tuning)
        assert mixed.critic == first.critic and mixed.process == second.process
        assert getattr(mixed, policy) == getattr(first, policy)
        # the agent's settings are the first row's, but the zeroing rule follows the process
        # model (MLAC zeroes its gradient near the bounds for an RBF process model)
        assert mixed.agent.gamma == first.agent.gamma
        if algo == "mlac":
            assert mixed.agent.zero_gradient_near_bounds == (second is rbf)
        assert cfg.from_dict(cfg.to_dict(mixed)) == mixed


def test_a_mix_without_a_process_model_or_of_one_kind_is_one_clear_error():
    with pytest.raises(cfg.ConfigError, match="SAC has no process model, so a mixed"):
        cfg.preset("sac", "rbf+llr")
    with pytest.raises(cfg.ConfigError, match="allowed: rbf, llr, rbf\\+llr, llr\\+rbf"):
        cfg.preset("mlac", "rbf+rbf")


def test_algo_is_fixed_by_the_preset():
    with pytest.raises(cfg.ConfigError, match="start from the 'rmac' preset"):
        cfg.set_field(cfg.preset("mlac", "llr"), "algo", "rmac")
    rmac = cfg.from_dict({"algo": "rmac", "reference": {"neighbours": 7}})
    assert rmac.actor is None and rmac.reference.neighbours == 7


def test_table_i_values():
    quick = cfg.preset("mlac", "rbf", "quick")
    assert quick.actor.learning_rate == 0.01 and quick.critic.isect == 0.9
    assert quick.process.centres == (10, 10, 10) and quick.process.learning_rate == 0.9
    assert quick.critic.lam == 0.65 and quick.actor.lam == 0.0 and quick.agent.gamma == 0.97
    llr = cfg.preset("sac", "llr", "best")
    assert (llr.critic.memory_size, llr.critic.neighbours) == (1000, 10)
    assert llr.process is None
    mlac = cfg.preset("mlac", "llr", "best")
    assert mlac.process.memory_size == 100 and mlac.process.neighbours == 10


def test_every_field_is_addressable_by_its_dotted_name():
    preset = cfg.preset("rmac", "llr")
    names = cfg.field_names(preset)
    assert "agent.exploration.sigma" in names and "reference.neighbours" in names
    for name in names:
        node = preset
        for part in name.split("."):
            node = getattr(node, part)
        assert cfg.set_field(preset, name, node) == preset  # set to its own value
    changed = cfg.set_field(preset, "agent.exploration.interval", 1)
    assert changed.agent.exploration.interval == 1 and preset.agent.exploration.interval == 3


def test_changing_an_approximator_kind_starts_from_its_defaults():
    changed = cfg.from_dict(
        {"critic": {"kind": "rbf", "centres": [5, 5]}}, cfg.preset("sac", "llr")
    )
    assert isinstance(changed.critic, cfg.RBFConfig) and changed.critic.centres == (5, 5)


def test_toml_files(tmp_path):
    good = tmp_path / "good.toml"
    good.write_text('[critic]\nneighbours = 12\n[agent]\nupdate_order = "code"\n')
    loaded = cfg.load_toml(good, cfg.preset("mlac", "llr"))
    assert loaded.critic.neighbours == 12 and loaded.agent.update_order == "code"
    bad = tmp_path / "bad.toml"
    bad.write_text("[critic\n")
    with pytest.raises(cfg.ConfigError, match="not valid TOML"):
        cfg.load_toml(bad, cfg.preset("mlac", "llr"))
    with pytest.raises(cfg.ConfigError, match="cannot read configuration file"):
        cfg.load_toml(tmp_path / "missing.toml", cfg.preset("mlac", "llr"))


@pytest.mark.parametrize(
    ("name", "value", "message"),
    [
        ("critic.isect", 0.5, "unknown configuration field 'critic.isect'"),
        ("episodes", 2.5, "episodes must be an integer"),
        ("agent.exploration.sigma", -1.0, "sigma must be >= 0"),
        ("actor.nearest_fallback", 1, "must be true or false"),
        ("critic.score", "fifo", "must be one of 'distance', 'residual'"),
        ("critic.rcond", 1.0, "rcond must be in [0, 1)"),
    ],
)
def test_bad_fields(name, value, message):
    with pytest.raises(cfg.ConfigError, match=message.replace("[", r"\[").replace(")", r"\)")):
        cfg.set_field(cfg.preset("mlac", "llr"), name, value)


def test_unknown_preset_names():
    with pytest.raises(cfg.ConfigError, match="unknown algo 'ppo'; allowed: sac, mlac, rmac"):
        cfg.preset("ppo", "llr")

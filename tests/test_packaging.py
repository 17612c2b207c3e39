"""The distribution: every package of the source tree is listed in ``pyproject.toml``."""

from pathlib import Path

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[1]


def test_every_package_is_in_the_distribution():
    settings = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    found = {
        ".".join(init.parent.relative_to(ROOT).parts)
        for top in ("mlac", "envs", "render")
        for init in (ROOT / top).rglob("__init__.py")
    }
    assert found <= set(settings["packages"]), sorted(found - set(settings["packages"]))
    assert settings["package-dir"]["envs.models"] == "models"

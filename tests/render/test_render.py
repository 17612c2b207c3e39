"""Offscreen rendering: frames, motion, frame counts, the MP4 file, and bad input."""

import math

import numpy as np
import pytest

import envs
from mlac.app.render import render_agent
from render import RenderError, Trajectory, frame_times, render_frames, write_video

pytestmark = pytest.mark.render


class Bang:
    """A stand-in agent: full voltage one way, then the other."""

    exploring = False

    def observe_first(self, timestep):
        self.k = 0

    def select_action(self, observation):
        self.k += 1
        return np.array([3.0 if self.k < 10 else -3.0])

    def observe(self, action, timestep):
        pass


@pytest.fixture(scope="module")
def trajectory():
    from render import record_episode

    env = envs.load("pendulum", "swingup", task_kwargs={"time_limit": 0.6})
    return record_episode(env, Bang(), "pendulum/swingup", {"time_limit": 0.6})


def test_recorded_trajectory(trajectory, tmp_path):
    assert trajectory.qpos.shape == (21, 1) and trajectory.actions.shape == (20, 1)
    assert trajectory.duration == pytest.approx(0.6)
    assert trajectory.qpos[0, 0] == pytest.approx(math.pi)
    loaded = Trajectory.load(trajectory.save(tmp_path / "t.npz"))
    np.testing.assert_array_equal(loaded.qpos, trajectory.qpos)


def test_frames_are_images_and_the_pendulum_moves(trajectory):
    frames = list(render_frames(trajectory, size=(160, 120), fps=30))
    assert len(frames) == 19  # 0 .. 0.6 s at 30 fps, not one per 0.03 s control step
    for frame in frames:
        assert frame.shape == (120, 160, 3) and frame.dtype == np.uint8
    assert frames[0].std() > 5  # not blank
    body = slice(24, None)  # below the overlay text
    moved = np.abs(frames[0][body].astype(int) - frames[-1][body].astype(int)).sum(axis=2)
    assert (moved > 30).sum() > 20
    plain = list(render_frames(trajectory, size=(160, 120), fps=30, overlay=False))
    assert not np.array_equal(plain[0][:20], frames[0][:20])  # the overlay is drawn


def test_frame_count_follows_fps_and_slow_motion(trajectory):
    assert len(frame_times(0.6, 10)) == 7
    assert len(frame_times(3.0, 30)) == 91
    assert len(frame_times(3.0, 30, slow_motion=2)) == 181
    assert len(list(render_frames(trajectory, size=(64, 48), fps=10, overlay=False))) == 7


def test_mp4_reads_back(trajectory, tmp_path):
    import imageio.v3 as iio

    frames = list(render_frames(trajectory, size=(160, 120), fps=30))
    path = write_video(iter(frames), tmp_path / "v.mp4", fps=30)
    video = iio.imread(path)
    assert video.shape == (19, 120, 160, 3)
    gif = write_video(iter(frames), tmp_path / "v.gif", fps=30)
    assert gif.stat().st_size > 1000


def test_bad_options_get_one_clear_message(trajectory, tmp_path):
    with pytest.raises(RenderError, match="unknown camera 'top'; the model's cameras: fixed"):
        next(render_frames(trajectory, camera="top"))
    with pytest.raises(RenderError, match="exceeds the model's offscreen buffer 1280x960"):
        next(render_frames(trajectory, size=(2000, 1000)))
    with pytest.raises(RenderError, match=r"must end in \.mp4 or \.gif"):
        write_video(iter([]), tmp_path / "v.avi")
    with pytest.raises(ValueError, match="does not exist"):
        render_agent(tmp_path / "missing.npz", tmp_path / "v.mp4")
    corrupt = tmp_path / "agent-seed0.npz"
    corrupt.write_bytes(b"\x00" * 64)
    with pytest.raises(ValueError, match="not a readable mlac agent file"):
        render_agent(corrupt, tmp_path / "v.mp4")


def final_returns(run) -> dict[int, float]:
    import csv

    with open(run / "returns.csv") as f:
        rows = list(csv.DictReader(f))
    last = max(int(r["episode"]) for r in rows)
    return {int(r["seed"]): float(r["return"]) for r in rows if int(r["episode"]) == last}


def test_render_cli_from_a_trained_agent(tmp_path, capsys):
    from mlac.app.cli import main

    run = tmp_path / "run"
    argv = ["train", "--algo", "sac", "--approx", "llr", "--episodes", "3", "--seed", "4"]
    assert main([*argv, "--out", str(run), "--quiet", "--video"]) == 0
    assert (run / "agent-seed4.mp4").stat().st_size > 1000
    out = tmp_path / "s.mp4"
    capsys.readouterr()
    assert main(["render", "--agent", str(run), "--out", str(out), "--size", "160x120"]) == 0
    assert out.stat().st_size > 1000
    # the printed return is the training's final (greedy) return, to the last digit
    assert f"return {final_returns(run)[4]!r} over" in capsys.readouterr().out
    assert main(["render", "--agent", str(run), "--size", "big"]) == 2


@pytest.mark.parametrize("approx", ["rbf", "llr"])
@pytest.mark.parametrize("algo", ["sac", "mlac", "rmac"])
def test_the_replayed_final_episode_is_the_trainings(tmp_path, algo, approx):
    """``mlac render`` replays the greedy final episode through the training's code path
    (``update`` and the greedy episode's learning included): the same return, bit for bit."""
    from mlac import config as cfg
    from mlac.app.experiment import replay_final_episode
    from mlac.app.train import train

    config = cfg.set_field(cfg.preset(algo, approx, "quick"), "episodes", 4)
    train(config, [3], tmp_path, workers=1, progress=False)
    result, _, _ = replay_final_episode(tmp_path / "agent-seed3.npz")
    assert result.greedy and result.episode == 3
    assert result.episode_return == final_returns(tmp_path)[3]


def test_the_switching_episode_renders_as_it_ran_in_training(tmp_path, capsys):
    """``mlac render --episode switch``: the switching agent's first MLAC episode, re-run
    from the experiment's start, with the training's return; a non-switching agent, or an
    episode outside the experiment, is one message, status 2, nothing written."""
    from mlac import config as cfg
    from mlac.app.cli import main
    from mlac.app.experiment import replay_episode
    from mlac.app.train import train

    config = cfg.set_field(cfg.preset("switch", "llr", "best"), "episodes", 5)
    config = cfg.set_field(config, "agent.switch_rule", "episode")
    config = cfg.set_field(config, "agent.switch_episode", 2)
    train(config, [3], tmp_path, workers=1, progress=False)
    import csv

    with open(tmp_path / "returns.csv") as f:
        trained = {int(r["episode"]): float(r["return"]) for r in csv.DictReader(f)}
    result, agent, _ = replay_episode(tmp_path / "agent-seed3.npz", 2)
    assert agent.switched_at == 2 and result.episode_return == trained[2]
    out = tmp_path / "switch.gif"
    capsys.readouterr()
    argv = ["render", "--agent", str(tmp_path), "--size", "80x60", "--fps", "10"]
    assert main([*argv, "--out", str(out), "--episode", "switch"]) == 0
    assert out.stat().st_size > 100
    assert "episode switch as it ran in training" in capsys.readouterr().out
    assert main([*argv, "--out", str(tmp_path / "x.gif"), "--episode", "9"]) == 2
    assert "outside the experiment" in capsys.readouterr().err
    other = tmp_path / "sac"
    train(cfg.set_field(cfg.preset("sac", "llr"), "episodes", 2), [0], other, workers=1,
          progress=False)  # fmt: skip
    assert main(["render", "--agent", str(other), "--episode", "switch", "--out",
                 str(tmp_path / "y.gif")]) == 2  # fmt: skip
    assert "not a switching agent" in capsys.readouterr().err
    assert not (tmp_path / "x.gif").exists() and not (tmp_path / "y.gif").exists()


def test_no_gl_backend_names_the_packages_to_install():
    import os
    import subprocess
    import sys

    code = (
        "import envs, numpy as np\n"
        "from render import RenderError, Trajectory, render_frames\n"
        "t = Trajectory('pendulum/swingup', 0.03, np.zeros((2, 1)), np.zeros((2, 1)),\n"
        "               np.zeros((1, 1)), np.zeros(1), np.zeros((2, 2)))\n"
        "try:\n"
        "    next(render_frames(t, size=(64, 48)))\n"
        "except RenderError as e:\n"
        "    print(e)\n"
    )
    env = {**os.environ, "MUJOCO_GL": "disable"}
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert "no OpenGL context" in result.stdout and "apt-get install libegl1" in result.stdout


def test_the_render_package_imports_nothing_of_the_application():
    import subprocess
    import sys

    code = "import sys, render; print(sorted(m for m in sys.modules if m.startswith('mlac.app')))"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0 and result.stdout.strip() == "[]", result.stderr


def test_the_overlay_names_joints_and_actuators_as_the_model_does(tmp_path):
    """Each plant's own joint and actuator names; a unit only where the model states it (a
    custom text ``unit:NAME``) and for a hinge (MuJoCo's radians): the pendulum's motor
    takes volts, the cart-pole's motor a plain command, a suite task's none."""
    from render.video import overlay_labels, overlay_text

    def line(env):
        joints, actuators = overlay_labels(env.physics.model.ptr)
        qpos = np.full(env.physics.model.nq, 4.0)  # an unlimited hinge shows 4 - 2 pi
        u = np.full(env.action_spec().shape, 0.5)
        return overlay_text(0.3, joints, actuators, qpos, u, -12.0)

    pendulum = line(envs.make("pendulum/swingup"))
    assert pendulum == "t = 0.30 s   hinge  -2.28 rad   motor  +0.50 V   return    -12.0"
    cartpole = line(envs.make("cartpole/swingup"))
    assert "slider  +4.00   hinge  -2.28 rad   motor  +0.50   return" in cartpole
    suite = line(envs.make("dm_control:cartpole/balance"))
    assert "slider  +4.00   hinge_1  -2.28 rad   slide  +0.50   return" in suite
    model = tmp_path / "arm.xml"
    model.write_text(
        """<mujoco><custom><text name="unit:lift" data="mm"/><text name="unit:push" data="N"/>
        </custom><worldbody><body><joint type="slide" name="lift" axis="0 0 1"/>
        <joint type="hinge" range="-1 1" limited="true"/><geom size="0.1" mass="1"/></body>
        </worldbody><actuator><motor name="push" joint="lift" ctrlrange="-1 1"/>
        <motor joint="lift" ctrlrange="-1 1"/></actuator></mujoco>"""
    )
    text = line(envs.make(f"mjcf:{model}"))
    # a limited hinge is not wrapped; an unnamed joint or actuator is named by its index
    assert "lift  +4.00 mm   joint 1  +4.00 rad   push  +0.50 N   actuator 1  +0.50   ret" in text
    assert " V " not in cartpole + suite + text and "position" not in text


@pytest.mark.parametrize("size", [(320, 240), (160, 120), (640, 480)])
def test_the_overlay_lies_within_the_frame(size):
    """At 320x240 the line once ran off the right edge: the font shrinks to fit, and where
    even its smallest is too wide, the parts wrap onto more lines; nothing is cut."""
    from PIL import Image, ImageDraw

    from render.video import _MARGIN, _draw_text, _fit_text

    text = "t = 10.30 s   cart  -0.95 m   hinge  -2.95 rad   slider  +3.00 N   return  -4442.1"
    width, height = size
    frame = _draw_text(np.full((height, width, 3), 128, np.uint8), text)
    black = np.flatnonzero((frame.sum(axis=2) == 0).any(axis=0))
    assert black.max() < width - 1  # the box ends inside the frame
    draw = ImageDraw.Draw(Image.new("RGB", size))
    font, lines = _fit_text(draw, text, width - 2 * _MARGIN, max(10, height // 32))
    assert all(draw.textlength(line, font=font) <= width - 2 * _MARGIN for line in lines)
    assert "   ".join(lines) == text  # every part shown

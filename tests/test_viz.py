"""Plotting and animation draw the data they are given, and nothing else.

The trajectories here are built by hand (no simulation), so what each panel or frame must
show is known exactly.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from acrobot import AcrobotParams, Push, Trajectory
from acrobot.dynamics import tip_position
from acrobot.viz import animate_trajectory, frame_indices, new_figure, plot_trajectory

PUSH = (5.0, 0.0, 0.4, 0.7)


def make_traj(t_final: float = 1.0, dt: float = 1e-2, push=None, limit=None) -> Trajectory:
    """A hand-made run: both joints swing sinusoidally, torque a ramp."""
    t = np.arange(int(round(t_final / dt)) + 1) * dt
    w = 2 * math.pi
    x = np.column_stack(
        [
            0.3 * np.sin(w * t),
            -0.6 * np.cos(w * t),
            0.3 * w * np.cos(w * t),
            0.6 * w * np.sin(w * t),
        ]
    )
    u = 10.0 * t - 3.0
    info = {"method": "rk4", "zoh": True, "dt": dt, "push": push, "torque_limit": limit}
    return Trajectory(t=t, x=x, u=u, params=AcrobotParams.paper(), info=info)


def first_line(ax):
    return ax.get_lines()[0]


# ----------------------------------------------------------------------- plot_trajectory
def test_panels_show_the_trajectory_data():
    traj = make_traj()
    fig = plot_trajectory(traj)
    axes = fig.axes
    assert len(axes) == 4
    # the same arithmetic on the same data: exact equality
    np.testing.assert_array_equal(axes[0].get_lines()[0].get_xdata(), traj.t)
    np.testing.assert_array_equal(axes[0].get_lines()[0].get_ydata(), np.degrees(traj.x[:, 0]))
    np.testing.assert_array_equal(axes[0].get_lines()[1].get_ydata(), np.degrees(traj.x[:, 1]))
    # θs and rs come from the model's CoM (eq. 10-15) via Trajectory.sip; within ±180° here,
    # so unwrapping adds exactly 0
    np.testing.assert_array_equal(first_line(axes[1]).get_ydata(), np.degrees(traj.theta_s))
    np.testing.assert_array_equal(first_line(axes[2]).get_ydata(), traj.r_s)
    np.testing.assert_array_equal(first_line(axes[3]).get_ydata(), traj.u)
    assert first_line(axes[3]).get_drawstyle() == "steps-post"  # ZOH torque
    for ax in axes:  # one shared time axis
        assert ax.get_xlim() == (traj.t[0], traj.t[-1])
    assert axes[0].get_shared_x_axes().joined(axes[0], axes[3])
    assert "[deg]" in axes[0].get_ylabel() and "[m]" in axes[2].get_ylabel()
    assert "[N m]" in axes[3].get_ylabel()


def test_com_angle_through_hanging_down_is_wrapped_with_a_break():
    """A straight Acrobot (θa = 0) turning once: θs = θp, which passes ±180° at t = 0.5 s;
    the plotted θs (like θp) is wrapped to ±180° with one break there, not a line across."""
    t = np.linspace(0.0, 1.0, 201)
    x = np.column_stack([2 * math.pi * t, 0 * t, 2 * math.pi + 0 * t, 0 * t])
    traj = Trajectory(t=t, x=x, u=0 * t, params=AcrobotParams.paper(), info={})
    fig = plot_trajectory(traj)
    for ax in fig.axes[:2]:
        line = first_line(ax)
        y, tt = np.asarray(line.get_ydata(), float), np.asarray(line.get_xdata(), float)
        assert np.isnan(y).sum() == 1 and np.isnan(tt).sum() == 1  # one break, at the wrap
        ok = np.isfinite(y)
        assert np.abs(y[ok]).max() <= 180.0
        # the wrapped angle of θp (θs = θp here: atan2 of the CoM position, rounding only)
        np.testing.assert_allclose(np.exp(1j * np.radians(y[ok])), np.exp(1j * x[:, 0]),
                                   rtol=0, atol=1e-9)  # fmt: skip


def test_upright_radius_reference_and_torque_limit_are_drawn():
    traj = make_traj(limit=8.0)
    axes = plot_trajectory(traj).axes
    refs = [ln.get_ydata()[0] for ln in axes[2].get_lines()[1:]]
    assert traj.params.r_upright in refs
    levels = {ln.get_ydata()[0] for ln in axes[3].get_lines()[1:]}
    assert {-8.0, 8.0} <= levels


@pytest.mark.parametrize("push", [None, PUSH])
def test_push_window_is_shaded_on_every_panel(push):
    traj = make_traj(push=list(push) if push else None)
    for ax in plot_trajectory(traj).axes:
        spans = list(ax.patches)
        if push is None:
            assert spans == []
        else:
            assert len(spans) == 1
            # Rectangle (matplotlib >= 3.9) or Polygon (3.8): read its extent back in data x
            ext = ax.transData.inverted().transform(spans[0].get_extents().get_points())
            # display-space round trip: float rounding of pixels only
            np.testing.assert_allclose(ext[:, 0], PUSH[2:], rtol=0, atol=1e-9)


def test_draws_into_given_axes_and_rejects_a_wrong_count():
    fig = new_figure()
    axes = fig.subplots(4, 1)
    assert plot_trajectory(make_traj(), ax=axes) is fig
    assert all(ax.get_lines() for ax in axes)
    with pytest.raises(ValueError, match=r"one Axes per panel \(4\)"):
        plot_trajectory(make_traj(), ax=axes[:3])


def test_figure_saves_without_a_display(tmp_path):
    import matplotlib.image as mpimg

    path = tmp_path / "f.png"
    plot_trajectory(make_traj(), title="hand-made").savefig(path, dpi=50)
    img = mpimg.imread(path)
    assert img.shape[:2] == (9 * 50, 8 * 50)  # default 8 x 9 in figure


# ----------------------------------------------------------------------- frames
def test_frame_indices_follow_fps_and_speed():
    t = np.arange(10001) * 1e-3  # 10 s at 1 ms
    idx, fps = frame_indices(t, fps=20)
    assert fps == 20 and len(idx) == 201  # 10 s x 20 fps, both ends
    np.testing.assert_array_equal(np.diff(idx), 50)  # 1/20 s = 50 samples
    idx2, _ = frame_indices(t, fps=20, speed=2.0)
    assert len(idx2) == 101 and idx2[-1] == 10000
    idx3, fps3 = frame_indices(t, fps=20, max_frames=51)
    assert len(idx3) == 51 and idx3[0] == 0 and idx3[-1] == 10000
    # playback duration kept: 50 intervals at fps3 last 10 s
    assert 50 / fps3 == pytest.approx(10.0, rel=1e-12)


def test_frame_indices_pick_the_nearest_sample_on_an_uneven_grid():
    t = np.array([0.0, 0.04, 0.07, 0.2])
    idx, _ = frame_indices(t, fps=20)  # frame times 0, 0.05, 0.1, 0.15, 0.2
    np.testing.assert_array_equal(idx, [0, 1, 2, 3, 3])  # nearest, not next


# ----------------------------------------------------------------------- animation
def test_gif_has_the_expected_frames_and_they_move(tmp_path):
    from PIL import Image

    traj = make_traj(t_final=1.0, push=list(PUSH))
    path = animate_trajectory(traj, tmp_path / "a.gif", fps=10, dpi=40)
    assert path == tmp_path / "a.gif"
    with Image.open(path) as im:
        assert im.n_frames == len(frame_indices(traj.t, 10)[0])
        assert im.size == (5 * 40, 5 * 40)  # 5 x 5 in figure
        frames = []
        for k in (0, 5):
            im.seek(k)
            frames.append(np.asarray(im.convert("RGB"), dtype=float))
    assert frames[0].std() > 1.0  # a scene, not a blank frame
    assert np.abs(frames[0] - frames[1]).max() > 0  # the links moved


def test_animation_draws_links_com_and_pendulum(tmp_path, monkeypatch):
    """Capture the artists of the last frame: they sit where the model says."""
    import matplotlib.animation as manim

    seen = {}
    orig = manim.FuncAnimation.__init__

    def spy(self, fig, func, *args, **kwargs):
        seen["fig"], seen["func"] = fig, func
        orig(self, fig, func, *args, **kwargs)

    monkeypatch.setattr(manim.FuncAnimation, "__init__", spy)
    push = Push(5.0, 0.0, 0.2, 0.3)
    traj = make_traj(t_final=0.5, push=[push.fx, push.fy, push.t_start, push.t_end])
    animate_trajectory(traj, tmp_path / "a.gif", fps=4, dpi=30)
    idx, _ = frame_indices(traj.t, 4)  # frames at t = 0, 0.25, 0.5 s
    for k in range(len(idx)):
        links, pendulum, com, _trail, clock, arrow = seen["func"](k)
        i = idx[k]
        elbow, tip = tip_position(traj.params, traj.x[i, :2])
        np.testing.assert_allclose(links.get_xydata(), [[0, 0], elbow, tip], atol=1e-12)
        ths, rs = traj.sip[i, :2]
        c = [-rs * math.sin(ths), rs * math.cos(ths)]  # (10): the CoM from θs, rs
        np.testing.assert_allclose(com.get_xydata()[0], c, atol=1e-12)
        np.testing.assert_allclose(pendulum.get_xydata(), [[0, 0], c], atol=1e-12)
        assert pendulum.get_linestyle() == "--"
        assert clock.get_text() == f"t = {traj.t[i]:6.2f} s"
        pushed = push.force(traj.t[i]) != (0.0, 0.0)
        assert arrow.get_visible() == pushed
        if pushed:  # head at the tip, tail behind it along -F (here -x)
            np.testing.assert_allclose(arrow.xy, tip, atol=1e-12)
            tail = np.asarray(arrow.get_position())
            assert tail[0] < tip[0] and tail[1] == pytest.approx(tip[1], abs=1e-12)
    assert [push.force(traj.t[i]) != (0.0, 0.0) for i in idx] == [False, True, False]


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"path": "a.mp4"}, "gif"),
        ({"fps": 0}, "fps"),
        ({"fps": 60}, "fps"),
        ({"speed": 0.0}, "speed"),
        ({"max_frames": 0}, "max_frames"),
    ],
)
def test_animation_rejects_bad_arguments(tmp_path, kwargs, match):
    kwargs = {"path": "a.gif", **kwargs}
    kwargs["path"] = tmp_path / kwargs["path"]
    with pytest.raises(ValueError, match=match):
        animate_trajectory(make_traj(), **kwargs)
    assert list(tmp_path.iterdir()) == []

"""Drawing episodes: env.render() frames, the Fig. 1 still and the GIF (uavmulti.envs.rendering)."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

import uavmulti
from uavmulti.analysis.evaluation import run_episode
from uavmulti.envs import rendering
from uavmulti.policies import make_policy


def played(scenario="paper/mobile_k4", n_uavs=2, slots=8, seed=0):
    env = uavmulti.parallel_env(scenario, n_uavs=n_uavs, render_mode="rgb_array", slots=slots)
    run_episode(env, make_policy("greedy"), seed)
    return env


def test_render_returns_rgb_uint8_and_is_deterministic():
    env = uavmulti.parallel_env("paper/mobile_k4", n_uavs=2, render_mode="rgb_array")
    env.reset(seed=0)
    for _ in range(3):
        env.step({a: 2 for a in env.agents})
    img = env.render()
    assert isinstance(img, np.ndarray) and img.dtype == np.uint8
    assert img.ndim == 3 and img.shape[2] == 3 and img.shape[0] > 200 and img.shape[1] > 200
    assert np.array_equal(img, env.render())  # same state, same pixels
    env.step({a: 3 for a in env.agents})
    later = env.render()
    assert later.shape == img.shape and not np.array_equal(later, img)


def test_render_before_reset_and_without_render_mode():
    env = uavmulti.parallel_env("paper/large_var_k4", render_mode="rgb_array")
    assert env.render().dtype == np.uint8  # area and hover points only
    assert uavmulti.parallel_env("paper/large_var_k4").render() is None


def test_gymnasium_env_renders():
    g = gymnasium.make(
        "uavmulti/Coverage-v0", scenario="paper/small_var_k4", render_mode="rgb_array", slots=4
    )
    g.reset(seed=1)
    g.step(1)
    img = g.render()
    assert img.dtype == np.uint8 and img.shape[2] == 3


def test_episode_view_matches_the_state():
    env = played()
    st = env.world
    v = rendering.episode_view(env)
    assert v.t == st.t == 8 and v.distinct == st.distinct_users
    assert v.trajectory.shape == (9, 2, 2)
    np.testing.assert_allclose(v.trajectory[-1], np.array(st.pos) * env.lattice.half)
    np.testing.assert_allclose(v.users_xy, env.users_at(8))
    assert v.users_start is not None  # mobile users: the start positions are kept
    v0 = rendering.episode_view(env, 0)
    assert v0.distinct == 0 and v0.trajectory.shape == (1, 2, 2)
    # covered-so-far grows with the coverage curve
    assert [rendering.episode_view(env, t).distinct for t in range(1, 9)] == st.curve
    with pytest.raises(ValueError, match="t: expected"):
        rendering.episode_view(env, 9)


def test_draw_episode_circles_at_visited_points():
    from matplotlib.collections import PatchCollection
    from matplotlib.figure import Figure

    env = played(scenario="paper/large_var_k4", n_uavs=1, slots=6)
    ax = Figure().add_subplot()
    rendering.draw_episode(ax, env, title="t")
    circles = [c for c in ax.collections if isinstance(c, PatchCollection)]
    visited = {tuple(p) for p in env.world.trajectory[1:] for p in p}
    assert len(circles) == 1 and len(circles[0].get_paths()) == len(visited)
    assert ax.get_title() == "t"
    # the 221 hover points are drawn
    assert any(
        len(c.get_offsets()) == 221 for c in ax.collections if not isinstance(c, PatchCollection)
    )


@pytest.mark.slow
def test_save_png_and_gif(tmp_path):
    from PIL import Image

    env = played(slots=4)
    png = rendering.save_episode_png(env, tmp_path / "a.png")
    with Image.open(png) as im:
        assert im.format == "PNG"
    gif = rendering.save_episode_gif(
        env, tmp_path / "a.gif", title="slot {t}/{slots}: {users}/{n_users}"
    )
    with Image.open(gif) as im:
        assert im.format == "GIF" and im.n_frames == 5
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.gif", "a.png"]


def test_no_fly_zones_are_drawn_as_translucent_polygons_and_absent_without_zones():
    from matplotlib.figure import Figure
    from matplotlib.patches import Polygon

    zones = [[[100, 100], [300, 100], [200, 300]], [[600, 600], [900, 600], [900, 800], [600, 800]]]
    env = uavmulti.parallel_env(
        "paper/large_var_k4", render_mode="rgb_array", slots=4, area__no_fly=zones
    )
    run_episode(env, make_policy("greedy"), 0)
    view = rendering.episode_view(env)
    assert [list(map(list, z)) for z in view.no_fly] == zones
    ax = Figure().add_subplot()
    rendering.draw_episode(ax, view)
    drawn = [p for p in ax.patches if isinstance(p, Polygon)]
    assert len(drawn) == 2
    for patch, zone in zip(drawn, zones, strict=True):
        assert np.allclose(patch.get_xy()[: len(zone)], zone)  # closed: the first vertex again
        assert 0.0 < patch.get_facecolor()[3] < 0.5  # translucent
    assert [p.get_label() for p in drawn] == ["no-fly zone", "_nolegend_"]  # one legend entry
    with_zones = env.render()
    plain = played(scenario="paper/large_var_k4", n_uavs=1, slots=4)
    assert rendering.episode_view(plain).no_fly == ()
    ax = Figure().add_subplot()
    rendering.draw_episode(ax, plain)
    assert not [p for p in ax.patches if isinstance(p, Polygon)]
    assert with_zones.shape == plain.render().shape

"""Buildings in pictures (:mod:`uavmulti.envs.map_layers`): filled footprints shaded by height,
one legend entry, under the no-fly zones; absent without buildings."""

from __future__ import annotations

import numpy as np
import pytest

import uavmulti
from uavmulti.analysis.evaluation import run_episode
from uavmulti.envs import rendering
from uavmulti.envs.map_layers import BUILDING_LOW, BUILDING_TALL, building_colours
from uavmulti.policies import make_policy


def test_taller_is_darker_and_the_scale_ends_at_the_tallest():
    cols = building_colours([0.0, 10.0, 30.0, 60.0])
    assert cols[0] == BUILDING_LOW and np.allclose(cols[-1], BUILDING_TALL)
    lum = [sum(c) for c in cols]
    assert lum == sorted(lum, reverse=True) and len(set(lum)) == 4


@pytest.mark.slow
def test_buildings_are_drawn_filled_with_one_legend_entry_under_the_zones():
    from matplotlib.collections import PolyCollection
    from matplotlib.figure import Figure
    from matplotlib.patches import Polygon

    zone = [[[100, 300], [300, 300], [200, 500]]]
    env = uavmulti.parallel_env(
        "radio/buildings_k4_urban", render_mode="rgb_array", slots=3, area__no_fly=zone
    )
    run_episode(env, make_policy("greedy"), 0)
    view = rendering.episode_view(env)
    fp = env.scenario.buildings
    assert view.buildings == fp.rings and view.building_heights == tuple(fp.heights.tolist())
    ax = Figure().add_subplot()
    rendering.draw_episode(ax, view)
    layers = [c for c in ax.collections if isinstance(c, PolyCollection)]
    assert len(layers) == 1 and len(layers[0].get_paths()) == len(fp)
    faces = layers[0].get_facecolors()
    tallest, lowest = int(np.argmax(fp.heights)), int(np.argmin(fp.heights))
    assert faces[tallest][:3].sum() < faces[lowest][:3].sum()  # darker is taller
    assert layers[0].get_label().startswith("buildings") and "54 m" in layers[0].get_label()
    (patch,) = [p for p in ax.patches if isinstance(p, Polygon)]
    assert patch.get_zorder() > layers[0].get_zorder()  # the zones over the buildings
    image = env.render()
    plain = uavmulti.parallel_env("radio/urban_h100", render_mode="rgb_array", slots=3)
    run_episode(plain, make_policy("greedy"), 0)
    assert rendering.episode_view(plain).buildings == ()
    ax = Figure().add_subplot()
    rendering.draw_episode(ax, plain)
    assert not [c for c in ax.collections if isinstance(c, PolyCollection)]
    assert image.shape == plain.render().shape and (image != plain.render()).any()

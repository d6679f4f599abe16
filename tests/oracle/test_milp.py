"""The time-expanded MILP's handling of HiGHS: its options and a solve stopped unproved."""

from __future__ import annotations

import types
import warnings

import pytest
import scipy.optimize
from test_solve import tiny

from uavmulti.envs.coverage import CoverageParallelEnv
from uavmulti.oracle import build_instance, plan_value
from uavmulti.oracle.milp import milp_solve


def _inst(seed: int = 1):
    env = CoverageParallelEnv(tiny(n_users=12, slots=5))
    env.reset(seed=seed)
    return build_instance(env)


def test_milp_options_are_all_understood_and_the_plan_scores_the_bound() -> None:
    """HiGHS gets no option it ignores (an ignored ``node_limit`` would drop the deterministic
    work cap); a proved solve reports its nodes and a plan worth its bound."""
    inst = _inst()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ub, plan, proved, nodes = milp_solve(inst, node_limit=50)
    assert proved and plan is not None and nodes >= 1
    assert plan_value(inst, plan)[0] == ub


def test_an_unproved_milp_bounds_by_the_dual_bound(monkeypatch: pytest.MonkeyPatch) -> None:
    """Stopped by its node limit (stubbed: HiGHS's result with status 1, no solution), the MILP
    proves nothing and bounds the users by the floor of its dual bound; nodes as HiGHS counts."""
    real = scipy.optimize.milp
    seen = {}

    def stopped(c, **kw):
        res = real(c, **kw)
        seen["best"] = int(round(-res.fun))
        return types.SimpleNamespace(
            status=1, x=None, fun=None, mip_dual_bound=res.fun - 0.5, mip_node_count=7
        )

    monkeypatch.setattr(scipy.optimize, "milp", stopped)
    ub, plan, proved, nodes = milp_solve(_inst())
    assert (ub, plan, proved, nodes) == (seen["best"], None, False, 7)  # floor(best + 0.5)
    # and no dual bound at all: the number of users any plan could cover
    monkeypatch.setattr(
        scipy.optimize,
        "milp",
        lambda c, **kw: types.SimpleNamespace(
            status=1, x=None, fun=None, mip_dual_bound=None, mip_node_count=3
        ),
    )
    ub2, plan2, proved2, nodes2 = milp_solve(_inst())
    assert (plan2, proved2, nodes2) == (None, False, 3) and ub2 >= ub

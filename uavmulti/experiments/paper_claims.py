"""The paper's claims (:func:`paper_claims`), in its own words (:data:`QUOTES`).

Each claim is a test on a sweep's cells (:class:`.claims.Claim`): the figure and scenario it is
about, the paper's words, what we test (a statistic and the set of its values the paper claims:
where the paper gives no number, such as "at par", "not too far" or "optimal", the test says how
we read it) and how the statistic is computed from the cells (:mod:`.claims`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from .claims import (
    LV4,
    LV8,
    MB4,
    MB8,
    SCENARIOS,
    SV4,
    SV8,
    Claim,
    Interval,
    Need,
    across,
    diff,
    level,
    mean_ratio,
    never_all,
    ratio,
)

__all__ = ["QUOTES", "paper_claims"]

_GT0 = Interval(0.0, low_open=True)
_LT0 = Interval(high=0.0, high_open=True)
_GT1 = Interval(1.0, low_open=True)
_LT1 = Interval(0.0, 1.0, low_open=True, high_open=True)


def _claim(
    fig: str,
    scn: str,
    paper: str,
    test: str,
    claimed: Interval,
    stat: tuple[tuple[Need, ...], Callable],
    digits: int = 2,
) -> Claim:
    return Claim(fig, scn, paper, test, claimed, stat[0], stat[1], digits)


#: The paper's words behind each claim (quoted as printed).
QUOTES = {
    "optimal": "“It takes about 500 training epochs for the algorithm to find an optimal path”",
    "15-20": "“the proposed rewards-based greedy algorithm performance is only about 15% - 20% "
    "less than that of the DQN-based approach”",
    "vs random": "“compared to random action selection method, a significant number of users "
    "are covered by the proposed methods”",
    "max": "“the maximum number of users that can be covered with a non-zero probability is "
    "also larger with the DQN based trajectories”",
    "clusters": "“the performance of both learning methods slightly deteriorates when the "
    "number of clusters increases”",
    "random clusters": "“while the opposite is true for the random action selection algorithm”",
    "delay random": "“both proposed learning algorithms result in much smaller average delays "
    "than with the random actions”",
    "delay greedy": "“the average delay with the greedy algorithm is not too far from the "
    "DQN-based learning algorithm”",
    "par": "“the proposed DQN and the rewards-based greedy methods are at par with each other, "
    "covering more than 70 and 50 users on average in four and eight cluster cases”",
    "never": "“the greedy algorithm is not able to find and provide coverage to all 100 users "
    "with non-zero probability”",
    "most": "“the DQN-based algorithm is able to find most of the users with non-zero probability”",
    "0.4": "“In the case of K = 4 clusters, [...] it is able to find all 100 users with more "
    "than 0.4 probability!”",
    "mobile greedy": "“the proposed DQN method covers significantly more users than the "
    "reward-based greedy method”",
    "mobile random": "“the proposed methods were able to cover a significantly more number of "
    "users compared to random actions in both cases” (conclusion)",
    "rnn": "“the proposed DQN method with RNN as the function estimator is slightly better than "
    "the one with CNN”",
    "mobile delay": "“the average delay experienced by users was significantly lower when using "
    "the proposed DQN method in contrast to random action selection method and reward-based "
    "greedy method”",
    "rnn delay": "“the DQN method with RNN resulted in fewer delays in the case of K = 4 clusters”",
}


def paper_claims(
    dqn: str = "dqn-paper", baselines: bool = True, scenarios: Sequence[str] = SCENARIOS
) -> list[Claim]:
    """The paper's claims with ``dqn`` as its DQN, in figure order; ``baselines``: also those
    about greedy and random alone (they do not depend on the DQN); ``scenarios``: those the
    claim about every scenario (Fig. 2) averages over."""
    q = f"`{dqn}`"
    cnn = "the CNN (`dqn-paper`)" if dqn == "dqn-paper" else f"{q} (an MLP: the same preset)"
    return [
        *_fig2_optimal(dqn, q, scenarios),
        *_fig3_users(dqn, q, baselines),
        *_fig4_delay(dqn, q, baselines),
        *_fig5_static(dqn, q, baselines),
        *_fig7_mobile(dqn, q, cnn),
        *_fig8_mobile_delay(dqn, q, cnn),
    ]


def _fig2_optimal(dqn: str, q: str, scenarios: Sequence[str]) -> list[Claim]:
    """Fig. 2: the DQN finds an optimal path, read as near the oracle over ``scenarios``."""
    c: list[Claim] = []
    if scenarios:
        where = "all six" if tuple(scenarios) == SCENARIOS else ", ".join(scenarios)
        c.append(
            _claim(
                "2",
                where,
                QUOTES["optimal"],
                f"{q} / oracle users, mean over the scenarios, ≥ 0.95 (our reading of optimal)",
                Interval(0.95),
                mean_ratio(scenarios, dqn, "oracle"),
                3,
            )
        )
    return c


def _fig3_users(dqn: str, q: str, baselines: bool) -> list[Claim]:
    """Fig. 3 (large variance): users covered against greedy and random, and with more clusters."""
    c: list[Claim] = []
    for s in (LV4, LV8):
        c.append(
            _claim(
                "3",
                s,
                QUOTES["15-20"],
                f"{q} / greedy users in [1.18, 1.25] (greedy 15–20 % below)",
                Interval(1 / 0.85, 1 / 0.80),
                ratio("users", s, dqn, "greedy"),
                3,
            )
        )
        c.append(
            _claim(
                "3",
                s,
                QUOTES["vs random"],
                f"{q} / random users > 1",
                _GT1,
                ratio("users", s, dqn, "random"),
                3,
            )
        )
        c.append(
            _claim(
                "3",
                s,
                QUOTES["max"],
                f"per seed, most users in one episode: {q} minus greedy, > 0",
                _GT0,
                diff("max_users", s, dqn, "greedy"),
                1,
            )
        )
    k8 = f"{LV4} → {LV8}"
    for lab in (dqn, "greedy") if baselines else (dqn,):
        c.append(
            _claim(
                "3",
                k8,
                QUOTES["clusters"],
                f"`{lab}` users with 8 clusters minus with 4, < 0",
                _LT0,
                across("users", lab, LV4, LV8),
            )
        )
    if baselines:
        c.append(
            _claim(
                "3",
                k8,
                QUOTES["random clusters"],
                "`random` users with 8 clusters minus with 4, > 0",
                _GT0,
                across("users", "random", LV4, LV8),
            )
        )
    return c


def _fig4_delay(dqn: str, q: str, baselines: bool) -> list[Claim]:
    """Fig. 4 (large variance): the mean delay against random and greedy."""
    c: list[Claim] = []
    for s in (LV4, LV8):
        for lab in (dqn, "greedy") if baselines else (dqn,):
            c.append(
                _claim(
                    "4",
                    s,
                    QUOTES["delay random"],
                    f"`{lab}` / random mean delay < 1",
                    _LT1,
                    ratio("delay", s, lab, "random"),
                    3,
                )
            )
        c.append(
            _claim(
                "4",
                s,
                QUOTES["delay greedy"],
                f"greedy / {q} mean delay in [0.80, 1.25] (our reading: within 25 %)",
                Interval(0.8, 1.25),
                ratio("delay", s, "greedy", dqn),
                3,
            )
        )
    return c


def _fig5_static(dqn: str, q: str, baselines: bool) -> list[Claim]:
    """Fig. 5 (small variance): DQN and greedy at par, above a floor; who finds every user."""
    c: list[Claim] = []
    for s, floor in ((SV4, 70.0), (SV8, 50.0)):
        c.append(
            _claim(
                "5",
                s,
                QUOTES["par"],
                f"{q} / greedy users in [0.90, 1.10] (our reading: within 10 %)",
                Interval(0.9, 1.1),
                ratio("users", s, dqn, "greedy"),
                3,
            )
        )
        for lab in (dqn, "greedy") if baselines else (dqn,):
            c.append(
                _claim(
                    "5",
                    s,
                    QUOTES["par"],
                    f"`{lab}` users > {floor:.0f}",
                    Interval(floor, low_open=True),
                    level("users", s, lab),
                    1,
                )
            )
        if baselines:
            c.append(
                _claim(
                    "5",
                    s,
                    QUOTES["never"],
                    "greedy episodes with U = 100, over every seed, = 0",
                    Interval(0.0, 0.0),
                    never_all(s, "greedy"),
                    0,
                )
            )
        c.append(
            _claim(
                "5",
                s,
                QUOTES["most"],
                f"per seed, most users in one episode: {q} minus greedy, > 0",
                _GT0,
                diff("max_users", s, dqn, "greedy"),
                1,
            )
        )
    c.append(
        _claim(
            "5",
            SV4,
            QUOTES["0.4"],
            f"{q} Pr(U = 100) > 0.4",
            Interval(0.4, low_open=True),
            level("p_all", SV4, dqn),
            3,
        )
    )
    return c


def _fig7_mobile(dqn: str, q: str, cnn: str) -> list[Claim]:
    """Fig. 7 (mobile users): users covered against greedy and random, the RNN against ``cnn``."""
    c: list[Claim] = []
    for s in (MB4, MB8):
        c.append(
            _claim(
                "7",
                s,
                QUOTES["mobile greedy"],
                f"{q} / greedy users > 1",
                _GT1,
                ratio("users", s, dqn, "greedy"),
                3,
            )
        )
        c.append(
            _claim(
                "7",
                s,
                QUOTES["mobile random"],
                f"{q} / random users > 1",
                _GT1,
                ratio("users", s, dqn, "random"),
                3,
            )
        )
        c.append(
            _claim(
                "7",
                s,
                QUOTES["rnn"],
                f"`dqn-rnn` minus {cnn} users > 0",
                _GT0,
                diff("users", s, "dqn-rnn", dqn),
            )
        )
    return c


def _fig8_mobile_delay(dqn: str, q: str, cnn: str) -> list[Claim]:
    """Fig. 8 (mobile users): the mean delay against greedy and random, the RNN against ``cnn``."""
    c: list[Claim] = []
    for s in (MB4, MB8):
        for other in ("greedy", "random"):
            c.append(
                _claim(
                    "8",
                    s,
                    QUOTES["mobile delay"],
                    f"{q} / {other} mean delay < 1",
                    _LT1,
                    ratio("delay", s, dqn, other),
                    3,
                )
            )
    c.append(
        _claim(
            "8",
            MB4,
            QUOTES["rnn delay"],
            f"`dqn-rnn` minus {cnn} mean delay < 0",
            _LT0,
            diff("delay", MB4, "dqn-rnn", dqn),
        )
    )
    return c

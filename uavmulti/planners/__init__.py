"""Search-based planners below the policies: the planning view of an episode
(:mod:`~uavmulti.planners.planning`) and the look-ahead search (:mod:`~uavmulti.planners.lookahead`),
used by the ``lookahead`` and greedy policies and by the generalist's demonstrations."""

"""The machinery every learner and experiment shares: protocol, loop, records, runner.

:mod:`~lfd_agents.core.protocol` defines the ask/tell protocol (numbered frozen
queries and results, :class:`~lfd_agents.core.protocol.BaseAgent`'s validation);
:mod:`~lfd_agents.core.runner` is the one loop that connects an agent to a world and
its teacher (with callbacks for what a caller watches); :mod:`~lfd_agents.core.history`
saves what a run produced; :mod:`~lfd_agents.core.sweep` runs experiments as
checkpointed, resumable sets of independent runs whose records name the code they ran
with (:mod:`~lfd_agents.core.provenance`); :mod:`~lfd_agents.core.plotting` holds the
figure helpers. Nothing here knows a task domain or a learning method.
"""

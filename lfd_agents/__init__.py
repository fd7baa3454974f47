"""Learners from demonstration behind one ask/tell interface, and their baselines.

The packages, from the bottom up: :mod:`~lfd_agents.core` (the ask/tell protocol, the
runner, histories, the experiment sweep and provenance), :mod:`~lfd_agents.maths` (pure
functions), :mod:`~lfd_agents.primitives` (movement primitives as estimators),
:mod:`~lfd_agents.learners` (the agents of thesis chapters 3-5 and the RL adapters),
:mod:`~lfd_agents.experiments` (the thesis's experiments, registered by their studies)
and :mod:`~lfd_agents.cli` (the ``lfd`` command). The names below are the ones most
users need.
"""

from lfd_agents.core.history import History, ResultRecord
from lfd_agents.core.protocol import Agent, BaseAgent, Modality, Query, Result
from lfd_agents.core.runner import evaluate, run
from lfd_agents.learners.active import ActiveProMPAgent
from lfd_agents.learners.rhythmic import FMPAgent, ProMPAgent
from lfd_agents.primitives.bayesian_promp import BayesianProMP
from lfd_agents.primitives.fmp import FourierMP
from lfd_agents.primitives.promp import ProMP

__version__ = "0.1.0"

__all__ = [
    "ActiveProMPAgent",
    "Agent",
    "BaseAgent",
    "BayesianProMP",
    "FMPAgent",
    "FourierMP",
    "History",
    "Modality",
    "ProMP",
    "ProMPAgent",
    "Query",
    "Result",
    "ResultRecord",
    "evaluate",
    "run",
]

"""Learners from demonstration behind one ask/tell interface, and their baselines."""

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

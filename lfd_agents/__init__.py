"""Learners from demonstration behind one ask/tell interface, and their baselines."""

from lfd_agents.active import ActiveProMPAgent
from lfd_agents.bayesian_promp import BayesianProMP
from lfd_agents.fmp import FourierMP
from lfd_agents.history import History, ResultRecord
from lfd_agents.promp import ProMP
from lfd_agents.protocol import Agent, BaseAgent, Modality, Query, Result
from lfd_agents.rhythmic import FMPAgent, ProMPAgent
from lfd_agents.runner import evaluate, run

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

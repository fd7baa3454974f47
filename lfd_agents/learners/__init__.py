"""Learners behind the ask/tell protocol, and the reinforcement-learning baselines.

Each learner is a :class:`~lfd_agents.core.protocol.BaseAgent` built on the primitives:
the rhythmic agents of thesis chapter 3 (:mod:`~lfd_agents.learners.rhythmic`), active
learning of a contextual Bayesian ProMP and its baselines (Random, GP, Conkey19,
Min-Lik: :mod:`~lfd_agents.learners.active`, chapter 4), active imitation, intrinsic
motivation and their arbitration (:mod:`~lfd_agents.learners.arbitration`, chapter 5);
:mod:`~lfd_agents.learners.rl` adapts the environments to stable-baselines3 (the ``rl``
extra). A learner never sees the simulator: the runner answers its queries.
"""

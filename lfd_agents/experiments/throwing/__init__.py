"""Waste throwing (thesis chapter 5): active imitation, intrinsic motivation, arbitration.

:mod:`~lfd_agents.experiments.throwing.methods` runs chapter 5's learners on
``lfd/PandaThrowing-v1`` (demonstrations from the throwing database, the 5 x 5 goal grid
as the task cost) and records Fig. 5.3's goal selection; :mod:`~.study` registers the
experiments (``throwing-database``, ``fig-5.3`` ... ``fig-5.8``) with their runs and
summaries; :mod:`~.figures` draws them.
"""

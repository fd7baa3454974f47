"""Pouring (thesis chapter 4): Bayesian-GMM ProMPs that request demonstrations where unsure.

:mod:`~lfd_agents.experiments.pouring.methods` runs active learning on a task (the
pouring tasks of either world: the thesis's granular ``-v0`` and the liquid ``-v1``)
and draws Fig. 4.10's entropy maps; :mod:`~.uncertainty` holds the toys of Section 4.5
(Figs. 4.3, 4.4); :mod:`~.study` registers the experiments (``toys-4.3-4.4``,
``pouring-databases``, ``pouring-{1,2,3}d``, ``fig-4.10``, and ``liquid-databases``,
``liquid-{1,2,3}d`` on the liquid) with their runs and summaries; :mod:`~.figures` draws
them.
"""

"""Movement primitives: the representations learners fit and generate movements from.

Basis functions (:mod:`~lfd_agents.primitives.basis`), ProMPs and their mixtures
(:mod:`~lfd_agents.primitives.promp`, thesis chapter 3's baselines), Fourier movement
primitives (:mod:`~lfd_agents.primitives.fmp`, chapter 3), the Bayesian-GMM ProMP
conditioned on a context (:mod:`~lfd_agents.primitives.bayesian_promp`, chapter 4) and
the robot-object ProMP (:mod:`~lfd_agents.primitives.movement_model`, chapter 5). They
follow scikit-learn's estimator conventions (keyword hyperparameters, learned state
ending in ``_``, ``random_state``) and know nothing of the ask/tell protocol.
"""

"""Learning the CPTs while the robot runs: from the readings and the falls it observes.

:mod:`~learning.online.counts`
    Exact streaming counts with a forgetting factor over a Dirichlet prior.
:mod:`~learning.online.em`
    Stepwise EM of the factor and fall CPTs when only the readings and the
    falls are observed (the factors latent), the E-step exact.
:mod:`~learning.online.labels`
    Delayed labels: a row's Z is known once its horizon has passed, or a fall ends it.
:mod:`~learning.online.checkpoint`
    The counts on disk after every run, written so that a crash loses none.
:mod:`~learning.online.baselines`
    pgmpy's ``fit_update`` and an online logistic regression, scored on the
    same stream the same way (prequentially).
:mod:`~learning.online.runs`
    The online-learning course runs (``falling-risk online``); the one
    module here that imports :mod:`robot`.
"""

from learning.online.counts import StreamingCounts

__all__ = ["StreamingCounts"]

"""From simulated falls to a Falling Risk model: campaigns, estimators, evaluation, the training pipeline.

``learning.campaign``
    Making the data: campaign configs (seeded distributions of episode
    conditions), running their DART episodes in parallel into parquet
    batches that resume, and labelling the episodes' rows into the training
    table. With :mod:`learning.online.runs` and the command line, the only
    part of ``learning`` that imports :mod:`robot`.
Estimators
    :mod:`~learning.cpt` (CPTs from counts with Dirichlet priors),
    :mod:`~learning.em` (EM with soft evidence, factors labelled or latent),
    :mod:`~learning.structure` (structure search within the core's layers),
    :mod:`~learning.baselines` (the hand-set model, logistic regression,
    gradient boosting and a threshold rule, as estimators),
    :mod:`~learning.classifier` (the network as a scikit-learn classifier of
    arrays, for scikit-learn's model selection). They follow scikit-learn's
    convention (:mod:`~learning.base`: hyper-parameters in the constructor,
    ``fit`` returns the estimator, fitted attributes end in ``_``,
    ``predict_proba``) and, but for the classifier, take the training table
    whole; they use only :mod:`falling_risk`.
:mod:`~learning.evaluation`
    Scores of a risk on held-out episodes: ranking, calibration, lead time.
:mod:`~learning.pipeline`
    The offline pipeline (``falling-risk train``): campaign, labels,
    structure, CPTs, baselines and their comparison, to a model file and
    its report.
:mod:`~learning.online`
    Learning while the robot runs: exact streaming counts, stepwise EM on
    what the robot observes, delayed labels, checkpoints, and the
    online-learning course runs (``falling-risk online``).

Imports point one way: ``learning`` uses :mod:`robot` and
:mod:`falling_risk`; neither of them uses ``learning``.
"""

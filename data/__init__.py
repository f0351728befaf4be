"""The toolkit's bundled data, installed as the package ``falling_risk.data``.

``models/`` (the learned default model with its report and campaign, the
hand-set paper model), ``courses/`` (named courses, TOML), ``campaigns/``
(campaign configs, TOML) and ``measurements/`` (the demo sequence). Find a
file with :func:`falling_risk.bundled.bundled_path`.
"""

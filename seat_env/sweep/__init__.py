"""``seat-env sweep``: seed and hyper-parameter studies of ``seat-env train`` on Ray Tune.

:mod:`.spec` reads ``configs/sweep/*.yaml``; :mod:`.validation` scores a policy
against the fronts of every causal family (their envelope is the metric) on the
validation seeds; :mod:`.trainable` is the
Tune trial; :mod:`.results` writes the tables, ``best.zip`` and its card;
:mod:`.driver` starts or resumes the Tune run; :mod:`.cluster` connects to Ray
(a local Ray of the run's own, or a cluster at an address) and says which;
:mod:`.tune_progress` reports a sweep's progress in logs. Importing this package
imports neither Ray nor torch.
"""

"""``seat-env sweep``: seed and hyper-parameter studies of ``seat-env train`` on Ray Tune.

:mod:`.spec` reads ``configs/sweep/*.yaml``; :mod:`.validation` scores a policy
against the classical front on the validation seeds; :mod:`.trainable` is the
Tune trial; :mod:`.results` writes the tables, ``best.zip`` and its card;
:mod:`.driver` starts or resumes the Tune run. Importing this package imports
neither Ray nor torch.
"""

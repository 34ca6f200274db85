"""Stateful semi-active laws beyond the paper's sky-hook: the comfort laws of the
literature (ADD, mixed SH-ADD, groundhook, hybrid sky/groundhook), a clipped-optimal
law (LQG on the linearised seat, Dyke et al. 1996) and a causal model-predictive
controller on the nominal model.

Every law is a pure jitted function ``u = law(law_params, law_state, obs)`` of a
parameter vector, a per-plant state vector that the law updates itself, and the
observation of :mod:`seat_env.sensors` (never the plant's true state). Settings come
from the *model* preset; :mod:`seat_env.laws.spec` packs them (:func:`make_law`),
:mod:`seat_env.laws.rollout` runs them in the kernel's closed loop, batched.
The equations, settings and their sources are in ``docs/baselines.md``.
"""

"""Stateful semi-active laws beyond the paper's sky-hook: the comfort laws of the
literature (ADD, mixed SH-ADD, groundhook, hybrid sky/groundhook), a clipped-optimal
law (LQG on the linearised seat, Dyke et al. 1996) and a causal model-predictive
controller on the nominal model.

Every law is a pure jitted function ``u = law(law_params, law_state, obs)`` of a
parameter vector (:data:`seat_env.laws.layout.LAW`, the law's settings in its
``law_specific`` tail), a per-plant state vector that the law updates itself, and
the observation of :mod:`seat_env.sensors` (never the plant's true state). They sit
behind the closed loop's one law dispatch, :func:`seat_env.control.law_u` (and
:func:`~seat_env.control.law_start`), so every rollout of :mod:`seat_env.simulate`
runs them. Settings come from the *model* preset; :mod:`seat_env.laws.spec` packs
them (:func:`~seat_env.laws.spec.make_law`).
The equations, settings and their sources are in ``docs/results/front.md``.
"""

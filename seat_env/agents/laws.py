"""The stateful laws of :mod:`seat_env.laws` as agents: ADD, mixed SH-ADD,
groundhook, hybrid sky/groundhook, clipped-optimal LQG and the causal MPC.

Each agent runs the same jitted law as the batched benchmark
(:func:`seat_env.control.law_u` on its own parameter and state vectors), settings from the *model* preset; its state is
reset at every reset of the env it runs in (``wrap_env``), from the first observation.
``seat-env evaluate --agent mpc:x_bound=0.008`` (``NAME:key=value,...``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from seat_env.control import law_start, law_u
from seat_env.errors import InputError
from seat_env.laws.spec import make_law

from .base import Agent, ResettingEnv


class LawAgent(Agent):
    """A law of :func:`seat_env.laws.spec.make_law` on the observation."""

    name = "law"
    kind = ""

    def __init__(self, params, **settings):
        try:
            self.spec = make_law(self.kind, params, **settings)
        except (TypeError, ValueError) as exc:
            raise InputError(f"agent {self.name}: {exc}") from None
        self.u_min, self.u_max = params.u_min, params.u_max
        self._state = np.zeros(self.spec.state_size)
        self._fresh = True

    def reset(self) -> None:
        """The next observation starts a run: the law's state is rebuilt from it."""
        self._fresh = True

    def wrap_env(self, env):
        return ResettingEnv(env, self)

    def act(self, obs):
        o = np.asarray(obs, dtype=np.float64).reshape(-1)
        if self._fresh:
            self._state[:] = 0.0
            law_start(self.spec.params, o, self._state)
            self._fresh = False
        return np.array([law_u(self.spec.params, o, self._state)], dtype=np.float32)

    def predict(self, obs, state=None, episode_start=None, deterministic: bool = True):
        if np.asarray(obs).ndim == 2:
            raise InputError(f"agent {self.name} is stateful: it runs one env at a time")
        return self.act(obs), None

    def describe(self) -> dict[str, Any]:
        return {"agent": self.name, **self.spec.settings}


class ADDAgent(LawAgent):
    """Acceleration-driven damping (Savaresi et al. 2005): ``u_on`` or ``gain |a_seat|``."""

    name = kind = "add"


class SHADDAgent(LawAgent):
    """Mixed sky-hook / ADD (Savaresi & Spelta 2007): ``u_on``, ``f_cross`` (Hz)."""

    name = kind = "sh-add"


class GroundhookAgent(LawAgent):
    """Groundhook with the base as the ground body: ``gain`` (V s/m)."""

    name = kind = "groundhook"


class HybridAgent(LawAgent):
    """Hybrid sky/groundhook: ``gain`` (V s/m), ``alpha`` (the sky-hook share)."""

    name = kind = "hybrid"


class ClippedOptimalAgent(LawAgent):
    """Dyke's clipped-optimal law on an LQG design: ``q_x``, ``r_f``, ``design_load_kg``."""

    name = kind = "lqg"


class MPCAgent(LawAgent):
    """The causal sampled MPC on the nominal model: ``x_bound`` (m), ``horizon_s``, ..."""

    name = kind = "mpc"


AGENTS = {cls.kind: cls for cls in (ADDAgent, SHADDAgent, GroundhookAgent, HybridAgent, ClippedOptimalAgent,
                                    MPCAgent)}


def parse_law_spec(spec: str) -> tuple[str, dict[str, Any]]:
    """``NAME`` or ``NAME:key=value,...`` -> (name, settings); values are numbers or
    comma-free lists ``a/b/c`` (the MPC's ``levels``)."""
    name, _, rest = spec.partition(":")
    settings: dict[str, Any] = {}
    for item in filter(None, rest.split(",")):
        key, eq, value = item.partition("=")
        if not eq:
            raise InputError(f"agent {spec!r}: expected key=value, got {item!r}")
        try:
            settings[key.strip()] = (tuple(float(v) for v in value.split("/")) if "/" in value else float(value))
        except ValueError:
            raise InputError(f"agent {spec!r}: {key.strip()} must be a number, got {value!r}") from None
    return name, settings


def law_agent(spec: str, params) -> LawAgent:
    name, settings = parse_law_spec(spec)
    cls = AGENTS.get(name)
    if cls is None:
        raise InputError(f"unknown law agent {name!r} (known: {', '.join(AGENTS)})")
    known = _SETTINGS[name]
    bad = sorted(set(settings) - set(known))
    if bad:
        raise InputError(f"agent {name}: unknown setting {bad[0]!r} (known: {', '.join(known)})")
    return cls(params, **settings)


_SETTINGS = {"add": ("u_on", "gain"), "sh-add": ("u_on", "f_cross"), "groundhook": ("gain",),
             "hybrid": ("gain", "alpha"), "lqg": ("q_x", "r_f", "design_load_kg"),
             "mpc": ("x_bound", "horizon_s", "n_sub", "first_s", "levels", "ar_order", "w_x", "design_load_kg")}


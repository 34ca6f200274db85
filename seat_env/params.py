"""The plant's parameters: one frozen object, SI units, the spec's keys.

``PlantParams`` is the single source of every number the plant uses. It is
loaded from a flat YAML mapping (``configs/plant/paper.yaml``) by
:mod:`seat_env.presets`, packed once
into the kernel's parameter vector (:func:`seat_env.plant.kernel.pack`) and
passed unchanged to the simulator, the environment, the benchmarks and the
diagnosis. Optional effects (see :mod:`seat_env.plant.effects`) are further
fields of the same object, all off by default.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, fields
from typing import Any

from .errors import InputError

#: Keys the spec fixes for the nominal model (plant-model.md), in that order.
NOMINAL_KEYS = (
    "m_frame", "k_spring", "x_stop", "k_stop", "c_stop",
    "f_coulomb", "v_friction", "c_friction", "u_min", "u_max", "g_sky",
    "c", "f0", "delta", "beta", "gamma", "a1", "a0", "b2", "b1", "b0", "t_mr", "k_mr",
)

#: Table 1 of the paper (MR damper, eqs. 2-5); never calibrated.
TABLE1 = dict(c=1000.0, f0=0.0, delta=400.0, beta=300.0, gamma=100.0, a1=40.0, a0=900.0,
              b2=-1.0, b1=20.0, b0=60.0, t_mr=0.01, k_mr=0.42)


@dataclass(frozen=True)
class PlantParams:
    """Seat suspension with an MR damper (paper eq. 1-7) plus optional effects.

    Nominal fields (spec ``plant-model.md``):

    ==============  =========  ====================================================
    key             unit       meaning
    ==============  =========  ====================================================
    m_frame         kg         moving frame of the suspension (m_1 = m_frame + load)
    k_spring        N/m        both tension springs together (2 F_cx1 = k_spring x)
    x_stop          m          free travel to either limit stop (F_cx2)
    k_stop, c_stop  N/m, Ns/m  limit-stop stiffness and damping
    f_coulomb       N          sliding friction in the guides (F_dx2)
    v_friction      m/s        velocity scale of the tanh friction law
    c_friction      N s/m      viscous friction in the guides
    u_min, u_max    V          control-voltage limits (eq. 7)
    g_sky           V s/m      sky-hook gain (eq. 6), the preset's controller setting
    c, f0           N/m, N     damper stiffness and static force (eq. 2)
    delta,beta,gamma -, 1/m^2  Bouc-Wen shape (eq. 3)
    a1, a0          Ns/(Am),   d = a1 i + a0 (eq. 4)
                    Ns/m
    b2, b1, b0      N/A^2.. N  alpha = b2 i^2 + b1 i + b0 (eq. 4)
    t_mr, k_mr      s, A/V     current lag t_mr i' + i = k_mr u (eq. 5)
    ==============  =========  ====================================================

    Effect fields (all off by default; physics and ranges in
    :mod:`seat_env.plant.effects`): ``body_mass_ratio``, ``body_f_hz``,
    ``body_zeta``, ``body2_mass_ratio``, ``body2_f_hz``, ``body2_zeta``
    (human_body); ``delay_s``, ``driver_tau_s`` (control_delay); ``f_stiction``, ``v_stribeck``
    (stiction); ``free_play_m``, ``free_play_hold`` (free_play); ``k_mount``, ``c_mount``
    (mount_compliance).
    """

    m_frame: float = 33.7
    k_spring: float = 1950.0
    x_stop: float = 0.0121
    k_stop: float = 2.34e5
    c_stop: float = 300.0
    f_coulomb: float = 37.9
    v_friction: float = 0.01
    c_friction: float = 130.0
    u_min: float = 0.0
    u_max: float = 7.9
    g_sky: float = 163.0
    c: float = TABLE1["c"]
    f0: float = TABLE1["f0"]
    delta: float = TABLE1["delta"]
    beta: float = TABLE1["beta"]
    gamma: float = TABLE1["gamma"]
    a1: float = TABLE1["a1"]
    a0: float = TABLE1["a0"]
    b2: float = TABLE1["b2"]
    b1: float = TABLE1["b1"]
    b0: float = TABLE1["b0"]
    t_mr: float = TABLE1["t_mr"]
    k_mr: float = TABLE1["k_mr"]
    # --- optional effects (off by default) ---
    body_mass_ratio: float = 0.0
    body_f_hz: float = 4.0
    body_zeta: float = 0.3
    body2_mass_ratio: float = 0.0
    body2_f_hz: float = 8.0
    body2_zeta: float = 0.3
    delay_s: float = 0.0
    driver_tau_s: float = 0.0
    f_stiction: float = 0.0
    v_stribeck: float = 0.015
    free_play_m: float = 0.0
    free_play_hold: float = 0.0
    k_mount: float = math.inf
    c_mount: float = 0.0

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                shown = repr(value) if len(repr(value)) <= 60 else repr(value)[:57] + "..."
                raise InputError(f"plant parameter {f.name!r}: expected a number, got {shown}")
            if math.isnan(value) or (math.isinf(value) and f.name != "k_mount"):
                raise InputError(f"plant parameter {f.name!r}: must be finite, got {value!r}")
            object.__setattr__(self, f.name, float(value))
        positive = ("m_frame", "v_friction", "t_mr", "k_mr", "body_f_hz", "body2_f_hz",
                    "v_stribeck", "k_mount")
        for name in positive:
            if getattr(self, name) <= 0.0:
                raise InputError(f"plant parameter {name!r}: must be > 0, got {getattr(self, name)!r}")
        non_negative = ("k_spring", "x_stop", "k_stop", "c_stop", "f_coulomb", "c_friction",
                        "body_mass_ratio", "body_zeta", "body2_mass_ratio", "body2_zeta",
                        "delay_s", "driver_tau_s", "f_stiction", "free_play_m", "free_play_hold", "c_mount", "a0")
        for name in non_negative:
            if getattr(self, name) < 0.0:
                raise InputError(f"plant parameter {name!r}: must be >= 0, got {getattr(self, name)!r}")
        if self.u_max < self.u_min:
            raise InputError(f"plant parameters: u_max ({self.u_max}) is below u_min ({self.u_min})")
        if self.body_mass_ratio + self.body2_mass_ratio >= 1.0:
            raise InputError("plant parameters: body_mass_ratio + body2_mass_ratio must be < 1")
        if self.free_play_hold > 1.0:
            raise InputError(f"plant parameter 'free_play_hold': at most 1, got {self.free_play_hold!r}")
        if self.driver_tau_s > MAX_DELAY_S:
            raise InputError(f"plant parameter 'driver_tau_s': at most {MAX_DELAY_S} s, got {self.driver_tau_s!r}")
        if self.delay_s > MAX_DELAY_S:
            raise InputError(f"plant parameter 'delay_s': at most {MAX_DELAY_S} s, got {self.delay_s}")

    def replace(self, **changes: Any) -> "PlantParams":
        """A copy with some fields changed (the object itself is immutable)."""
        unknown = sorted(set(changes) - FIELD_NAMES)
        if unknown:
            raise InputError(f"unknown plant parameter(s): {', '.join(unknown)}")
        return dataclasses.replace(self, **changes)

    def to_dict(self, nominal_only: bool = False) -> dict[str, float]:
        data = dataclasses.asdict(self)
        if nominal_only:
            return {k: data[k] for k in NOMINAL_KEYS}
        return data

    def m1(self, load_kg: float) -> float:
        """Suspended mass m_1 of eq. (1), kg."""
        return self.m_frame + load_kg


#: Longest control delay the kernel's delay line holds, s.
MAX_DELAY_S = 0.5

FIELD_NAMES = frozenset(f.name for f in fields(PlantParams))


#: Names that moved to :mod:`seat_env.presets` (loading and saving plant files).
#: Still importable from here for the modules not yet updated; the import cycle
#: this shim makes (params -> presets -> params) is a known import-linter
#: exception, removed with the shim.
_MOVED_TO_PRESETS = {"preset_path": "preset_path", "params_from_mapping": "params_from_mapping",
                     "check_effect_ranges": "check_effect_ranges", "load_params": "load_params",
                     "save_params": "save_params", "_yaml_float": "yaml_float"}


def __getattr__(name: str):
    if name in _MOVED_TO_PRESETS:
        from . import presets

        return getattr(presets, _MOVED_TO_PRESETS[name])
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

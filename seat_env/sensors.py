"""What the seat's sensors give a controller: the observation vector.

========  =========  ==============================================================
index     unit       entry
========  =========  ==============================================================
0 a_seat  m/s^2      seat accelerometer (fore-aft)
1 a_base  m/s^2      base (cab floor / platform) accelerometer
2 x_rel   m          suspension displacement sensor, ``q_1 - q_s``
3 v_rel   m/s        its time derivative (relative velocity)
4 v_abs   m/s        absolute seat velocity estimate: the seat's inertial velocity
                     through a first-order high-pass at ``f_hp`` (a leaky integrator
                     of the seat accelerometer, as a real controller computes it)
5 u_prev  V          the voltage applied over the last control step (after eq. 7)
========  =========  ==============================================================

Sensors are ideal otherwise: noise, bias and dead time of real sensors are not
modelled here (a control delay is a plant effect, :mod:`seat_env.plant.effects`).
"""

from __future__ import annotations

from .layout import Layout

#: The observation vector (the table above).
OBS = Layout(
    "observation",
    ("a_seat", "seat accelerometer (fore-aft), m/s^2"),
    ("a_base", "base accelerometer, m/s^2"),
    ("x_rel", "suspension displacement q_1 - q_s, m"),
    ("v_rel", "relative velocity, m/s"),
    ("v_abs", "absolute seat velocity estimate (high-pass at f_hp), m/s"),
    ("u_prev", "voltage applied over the last control step, V"),
)
OBS_NAMES = OBS.names

#: Sensor ranges used as the observation space's bounds; readings saturate there.
OBS_LIMITS = (50.0, 50.0, 0.25, 5.0, 5.0, 100.0)

#: Default corner of the absolute-velocity estimator's high-pass, Hz.
F_HP_DEFAULT = 0.05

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

Sensors are ideal otherwise; noise, bias and dead time are wrappers
(:mod:`seat_env.wrappers`), not physics.
"""

from __future__ import annotations

O_A_SEAT, O_A_BASE, O_X_REL, O_V_REL, O_V_ABS, O_U_PREV = range(6)
NO = 6
OBS_NAMES = ("a_seat", "a_base", "x_rel", "v_rel", "v_abs", "u_prev")

#: Sensor ranges used as the observation space's bounds; readings saturate there.
OBS_LIMITS = (50.0, 50.0, 0.25, 5.0, 5.0, 100.0)

#: Default corner of the absolute-velocity estimator's high-pass, Hz.
F_HP_DEFAULT = 0.05

"""Gymnasium registration of seat-env's environments.

:func:`register_envs` registers ``SeatSuspension-v0`` (string entry points only,
so numba loads when an env is made, not when it is registered) with
``max_episode_steps`` of one 30 s episode at the 100 Hz control rate, and the
native vector env (:class:`seat_env.vector.SeatSuspensionVectorEnv`) as its
``vector_entry_point``. ``import seat_env`` calls it; there is no interpreter-start
hook. The two documented ways to make the env from another project::

    import gymnasium as gym
    env = gym.make("seat_env:SeatSuspension-v0")     # Gymnasium imports seat_env first

    import seat_env
    gym.register_envs(seat_env)                      # a no-op that keeps the import
    env = gym.make("SeatSuspension-v0")
    venv = gym.make_vec("SeatSuspension-v0", num_envs=8)

``SeatSuspension-v0``: the damper voltage action in volts, six sensor
observations (:mod:`seat_env.sensors`), reward ``-(mean Wd-weighted a_seat^2) -
stop penalty`` (:mod:`seat_env.rewards`); 100 Hz control, 30 s episodes.
"""

ENV_ID = "SeatSuspension-v0"
CONTROL_HZ = 100.0
EPISODE_S = 30.0
MAX_EPISODE_STEPS = int(round(CONTROL_HZ * EPISODE_S))


def register_envs() -> None:
    from gymnasium.envs.registration import register, registry

    if ENV_ID in registry:
        return
    register(
        id=ENV_ID,
        entry_point="seat_env.env:SeatSuspensionEnv",
        vector_entry_point="seat_env.vector:SeatSuspensionVectorEnv",
        max_episode_steps=MAX_EPISODE_STEPS,
    )

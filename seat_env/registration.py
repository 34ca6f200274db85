"""Gymnasium registration of seat-env's environments (string entry points only).

Version history of ``SeatSuspension``:

- ``v0``: damper voltage action in volts, six sensor observations, reward
  ``-(mean Wd-weighted a_seat^2) - stop penalty``; 100 Hz control, 30 s episodes.
  seat-env 0.2: one RK4 step per 1 kHz sample (was two), contact crossings split,
  free play and compliant mounts at >= 2 kHz; TFE and s_tx move by < 1e-4 relative
  (``seat-env bench accuracy``), the interface is unchanged.
  seat-env 0.2.1: the excitation's fade-in is one real matrix product (the same
  signals to 4e-16 relative, so episodes are not bit-identical to 0.2.0's); the
  plant's arithmetic is unchanged bit for bit.
  seat-env 0.2.2: the fade-in's product and the RMS scaling in a fixed summation
  order (no BLAS; the signals move by < 4e-15 of their peak), and each control step
  starts from the derivative the last one ended with instead of re-evaluating it
  (a replay of a closed-loop run now equals it bit for bit). Measured against
  0.2.1: the rewards of a 30 s episode with 2 mm free play by <= 5e-10 relative,
  the TFE of a 60 s sky-hook run by 3e-14. The interface is unchanged.
  seat-env 0.2.3: speed only (the vector env's threads share its sub-envs in
  chunks); every observation, reward and excitation equals 0.2.2's bit for bit.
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

"""The shipped PPO policy (seat_env/agents/pretrained/best.zip) on SeatSuspension-v0.

    python agents/evaluate_pretrained.py [DURATION_S]

Needs the train extra (Stable-Baselines3 and torch): pip install "seat-env[train]".
The policy file is read as tensors only, never unpickled.
"""

import sys

from seat_env.agents import PRETRAINED, load_agent
from seat_env.agents.evaluate import evaluate


def main(duration_s: float = 30.0) -> None:
    agent = load_agent(str(PRETRAINED / "best.zip"))
    print(agent.describe())
    for row in evaluate(agent, 55.0, [1.02, 1.36, 1.91], duration_s, seed=1):
        print(f"rms {row['rms_ms2']:.2f} m/s^2: TFE {row['tfe']:.3f}  s_tx {row['s_tx_mm']:.1f} mm  "
              f"mean reward {row['mean_reward']:.4f}")


if __name__ == "__main__":
    main(float(sys.argv[1]) if len(sys.argv) > 1 else 30.0)

"""The classical agents of seat_env.agents on SeatSuspension-v0: TFE and stroke at 55 kg.

    python agents/evaluate_classical.py [DURATION_S]
"""

import sys

from seat_env.agents import load_agent
from seat_env.agents.evaluate import evaluate
from seat_env.presets import load_params


def main(duration_s: float = 30.0) -> None:
    model = load_params("paper")  # the agents read the model preset, never the plant's truth
    for spec, settings in (("constant", {"u": 0.0}), ("skyhook", {}), ("guard", {"x_guard": 0.008})):
        agent = load_agent(spec, model, **settings)
        for row in evaluate(agent, 55.0, [1.02, 1.36, 1.91], duration_s, seed=1, plant=model):
            print(f"{spec:<9} rms {row['rms_ms2']:.2f} m/s^2: TFE {row['tfe']:.3f}  s_tx {row['s_tx_mm']:.1f} mm")


if __name__ == "__main__":
    main(float(sys.argv[1]) if len(sys.argv) > 1 else 30.0)

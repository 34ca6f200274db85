"""``seat-env export-policy P.zip --out DIR``: the deterministic actor as ONNX plus its contract.

``DIR/policy.onnx`` maps the raw observation (float32, shape ``(batch, 6 *
frame_stack)``: the sensors of :mod:`seat_env.sensors`, oldest frame first) to the
damper voltage in V (``(batch, 1)``): the observation scale, the network, the
clip to [-1, 1] and the rescale to ``[u_min, u_max]`` are all inside the graph.
``DIR/policy.json`` is the contract (:data:`seat_env.deploy.CONTRACT_VERSION`):
observation layout and units, control rate, action range, frame stack, the plant
preset the policy was trained on, the ONNX file's SHA-256 and the source zip's.
The policy is loaded safely (:func:`seat_env.agents.policy.build_model`); the export is
checked against SB3's deterministic actions before anything is written.
"""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any

import numpy as np

from seat_env.atomic import atomic_write, check_target, write_json
from seat_env.deploy import CONTRACT_VERSION, INPUT, ONNX_NAME, OUTPUT, CONTRACT_NAME
from seat_env.errors import InputError
from seat_env.sensors import OBS, OBS_NAMES

from .policy import PolicyAgent, build_model

OBS_UNITS = ("m/s^2", "m/s^2", "m", "m/s", "m/s", "V")
OPSET = 18


def _actor_module(agent: PolicyAgent):
    """A torch module: raw stacked observation -> volts, SB3's deterministic action inside.

    The network runs in float64 and its action is rounded to float32, so the graph
    gives the correctly rounded action whichever runtime's kernels evaluate it;
    scaling and rescaling are SB3's float32 operations in SB3's order."""
    import torch

    policy = build_model(agent.meta, agent.path).policy.double()
    algo = agent.meta["algo"]
    n = agent.history.n
    scale = agent.obs_scale if agent.obs_scale is not None else np.ones(OBS.size, np.float32)
    lo, hi = agent.u_min, agent.u_max

    class Actor(torch.nn.Module):
        def __init__(self):
            super().__init__()
            self.policy = policy
            self.register_buffer("scale", torch.tensor(np.tile(scale, n), dtype=torch.float32))

        def forward(self, obs):  # the same float32 operations, in the same order, as PolicyAgent
            x = (obs / self.scale).double()
            # the feature extractors directly: SB3's preprocessing would cast back to float32
            if algo == "ppo":
                feats = self.policy.pi_features_extractor(x)
                a = self.policy.action_net(self.policy.mlp_extractor.forward_actor(feats))
            elif algo == "sac":
                actor = self.policy.actor
                a = torch.tanh(actor.mu(actor.latent_pi(actor.features_extractor(x))))
            else:
                a = self.policy.actor.mu(self.policy.actor.features_extractor(x))
            a = a.float()
            if agent.rescale:
                return lo + (torch.clamp(a, -1.0, 1.0) + 1.0) * 0.5 * (hi - lo)
            return torch.clamp(a, lo, hi)

    return Actor().eval()


def onnx_bytes(agent: PolicyAgent) -> bytes:
    import logging
    import warnings

    import torch

    module = _actor_module(agent)
    example = torch.zeros((2, OBS.size * agent.history.n), dtype=torch.float32)
    batch = torch.export.Dim("batch", min=1)
    log = logging.getLogger("torch.onnx")
    level = log.level
    log.setLevel(logging.ERROR)  # the exporter's notes on absent torchvision ops
    with torch.no_grad(), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        prog = torch.onnx.export(module, (example,), None, input_names=[INPUT], output_names=[OUTPUT],
                                 opset_version=OPSET, dynamo=True, dynamic_shapes=({0: batch},),
                                 external_data=False, verify=False, verbose=False)
    log.setLevel(level)
    return prog.model_proto.SerializeToString()


def contract(agent: PolicyAgent, onnx_sha: str, zip_sha: str) -> dict[str, Any]:
    from seat_env.registration import CONTROL_HZ

    meta = agent.meta
    env = dict(meta.get("env", {}))
    n = agent.history.n
    return {
        "contract_version": CONTRACT_VERSION,
        "onnx": ONNX_NAME, "sha256": onnx_sha,
        "input": {"name": INPUT, "dtype": "float32", "shape": ["batch", OBS.size * n], "frame_stack": n,
                  "frames": "oldest first; at an episode's start the first observation repeated",
                  "observation": [{"index": i, "name": nm, "unit": u} for i, (nm, u) in
                                  enumerate(zip(OBS_NAMES, OBS_UNITS))],
                  "scaling": "none: raw sensor values in SI units (the scale is inside the graph)"},
        "output": {"name": OUTPUT, "dtype": "float32", "shape": ["batch", 1], "unit": "V",
                   "range": [agent.u_min, agent.u_max]},
        "control_hz": float(env.get("control_hz", CONTROL_HZ)),
        "hold": "the voltage is held over the control step",
        "trained_on": {"plant": env.get("plant", "paper"), "effects": env.get("effects"),
                       "randomize": env.get("randomize"), "load_kg": env.get("load_kg"),
                       "rms_ms2": env.get("rms_ms2")},
        "source": {"algo": meta.get("algo"), "timesteps": meta.get("timesteps"), "seed": meta.get("seed"),
                   "zip_sha256": zip_sha, "obs_scale": meta.get("obs_scale")},
    }


def export_policy(zip_path: str | Path, out: str | Path, overwrite: bool = False) -> dict[str, Any]:
    """Write ``out/policy.onnx`` and ``out/policy.json``; returns the contract. An
    existing export in ``out`` is refused before any work unless ``overwrite``."""
    out = check_target(out, "--out", folder=True)
    held = [name for name in (ONNX_NAME, CONTRACT_NAME) if (out / name).exists()]
    if held and not overwrite:
        raise InputError(f"{out}: holds {' and '.join(held)} already (--overwrite replaces the export)")
    agent = PolicyAgent.load(zip_path)
    blob = onnx_bytes(agent)
    err, n = _check_against_sb3(agent, blob)
    info = contract(agent, hashlib.sha256(blob).hexdigest(), hashlib.sha256(Path(zip_path).read_bytes()).hexdigest())
    info["check"] = {"observations": n, "max_abs_error_v": err}
    atomic_write(out / ONNX_NAME, lambda fh: fh.write(blob), binary=True)
    write_json(out / CONTRACT_NAME, info)
    return info


def episode_inputs(agent: PolicyAgent, n: int, seed: int = 0) -> np.ndarray:
    """``n`` raw (stacked) policy inputs from closed-loop episodes of ``agent`` on
    the nominal plant, 55-90 kg, 0.8-2 m/s^2 (30 s each, seeded)."""
    from seat_env.env import SeatSuspensionEnv
    from seat_env.history import ObsHistory

    env = SeatSuspensionEnv(plant=agent.meta.get("env", {}).get("plant", "paper"))
    runner = agent.wrap_env(env)
    out, k = [], 0
    while len(out) < n:
        obs, _ = runner.reset(seed=seed + k)
        raw = ObsHistory(agent.history.n)
        done = False
        while not done and len(out) < n:
            out.append(raw.push(obs))
            obs, _, _, done, _ = runner.step(agent.act(obs))
        k += 1
    return np.asarray(out, dtype=np.float32)


def sb3_volts(agent: PolicyAgent, inputs: np.ndarray) -> np.ndarray:
    """SB3's deterministic actions in V for raw stacked inputs (a batch)."""
    scale = agent.obs_scale if agent.obs_scale is not None else np.ones(OBS.size, np.float32)
    a, _ = agent.model.predict(inputs / np.tile(scale, agent.history.n), deterministic=True)
    return agent.volts(a)


#: Refuse an export further than this from SB3 (V): a wrong graph is off by volts. The
#: float64 graph is correctly rounded; what remains is SB3's own float32 rounding
#: (measured 5e-6 V for best.zip, up to 2e-5 V for a frame-stacked network).
REFUSE_V = 1e-4


def _check_against_sb3(agent: PolicyAgent, blob: bytes, n: int = 2000, tol: float = REFUSE_V) -> tuple[float, int]:
    """Max |ONNX - SB3| in V over ``n`` observations of real episodes; refuses above ``tol``."""
    import onnxruntime as ort

    x = episode_inputs(agent, n, seed=77)
    sess = ort.InferenceSession(blob, providers=["CPUExecutionProvider"])
    err = float(np.max(np.abs(sess.run([OUTPUT], {INPUT: x})[0] - sb3_volts(agent, x))))
    if not err <= tol:
        raise InputError(f"{agent.path}: the ONNX export differs from SB3's actions by {err:.2e} V; not written")
    return err, n

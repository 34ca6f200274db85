"""Running an exported policy on a stand controller: ``OnnxPolicy(DIR).act(obs) -> volts``.

Needs only numpy and onnxruntime (``pip install "seat-env[deploy]"``), no torch.
``DIR`` is what ``seat-env export-policy`` writes: ``policy.onnx`` and the contract
``policy.json`` (observation layout and units, control rate, action range,
frame stack, the plant it was trained on, the ONNX file's SHA-256). The checksum
is verified before the graph is loaded.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

import numpy as np

from .errors import InputError
from .history import ObsHistory

CONTRACT_VERSION = 1
CONTRACT_NAME = "policy.json"
ONNX_NAME = "policy.onnx"
INPUT, OUTPUT = "obs", "volts"


def read_contract(folder: str | Path) -> dict[str, Any]:
    folder = Path(folder)
    path = folder / CONTRACT_NAME
    if not path.is_file():
        raise InputError(f"{folder}: not an exported policy (no {CONTRACT_NAME}; write one with "
                         "seat-env export-policy)")
    try:
        info = json.loads(path.read_text())
    except (UnicodeDecodeError, json.JSONDecodeError):
        raise InputError(f"{path}: not valid JSON") from None
    if not isinstance(info, dict) or info.get("contract_version") != CONTRACT_VERSION:
        raise InputError(f"{path}: contract version {info.get('contract_version') if isinstance(info, dict) else None!r}"
                         f" is not {CONTRACT_VERSION}")
    return info


class OnnxPolicy:
    """An exported policy. ``act(obs)`` takes one raw observation (6 sensor values,
    SI units, :mod:`seat_env.sensors`) per control step and returns the voltage to
    hold, shape ``(1,)`` in V; it keeps the frame history itself (``reset()`` at
    the start of an episode)."""

    def __init__(self, folder: str | Path, threads: int = 1):
        try:
            import onnxruntime as ort
        except ImportError:
            raise InputError("seat_env.deploy needs onnxruntime (pip install \"seat-env[deploy]\")") from None
        self.folder = Path(folder)
        self.contract = info = read_contract(folder)
        blob_path = self.folder / info.get("onnx", ONNX_NAME)
        try:
            blob = blob_path.read_bytes()
        except OSError as exc:
            raise InputError(f"{blob_path}: cannot be read ({exc.strerror})") from None
        if hashlib.sha256(blob).hexdigest() != info.get("sha256"):
            raise InputError(f"{blob_path}: SHA-256 does not match {CONTRACT_NAME}; refused")
        opts = ort.SessionOptions()
        opts.intra_op_num_threads = opts.inter_op_num_threads = int(threads)
        opts.execution_mode = ort.ExecutionMode.ORT_SEQUENTIAL
        self._sess = ort.InferenceSession(blob, opts, providers=["CPUExecutionProvider"])
        self.frame_stack = int(info["input"]["frame_stack"])
        self.n_obs = len(info["input"]["observation"])
        self.u_min, self.u_max = (float(v) for v in info["output"]["range"])
        self.control_hz = float(info["control_hz"])
        self.history = ObsHistory(self.frame_stack)
        self._in = np.zeros((1, self.n_obs * self.frame_stack), np.float32)
        self._volts = np.zeros((1, 1), np.float32)
        self._bound = self._sess.io_binding()  # one step reuses the same two buffers
        self._bound.bind_cpu_input(INPUT, self._in)
        self._bound.bind_output(OUTPUT, "cpu", 0, np.float32, [1, 1], self._volts.ctypes.data)

    def reset(self) -> None:
        """Forget the observation history (a new episode or run)."""
        self.history.clear()

    def act(self, obs) -> np.ndarray:
        o = np.asarray(obs, dtype=np.float32).reshape(-1)
        if o.size != self.n_obs:
            raise ValueError(f"OnnxPolicy.act: expected {self.n_obs} sensor values, got {o.size}")
        self._in[0] = self.history.push(o)
        self._sess.run_with_iobinding(self._bound)
        return self._volts[0].copy()

    def act_batch(self, stacked: np.ndarray) -> np.ndarray:
        """Volts for a batch of already stacked inputs, shape ``(B, 6 * frame_stack)``."""
        return self._sess.run([OUTPUT], {INPUT: np.ascontiguousarray(stacked, dtype=np.float32)})[0]

    def latency_us(self, n: int = 20000) -> float:
        """Median time of one :meth:`act` over ``n`` calls after a warm-up, µs."""
        import time

        obs = np.zeros(self.n_obs, np.float32)
        for _ in range(min(n, 2000)):
            self.act(obs)
        times = np.empty(n)
        for k in range(n):
            t = time.perf_counter()
            self.act(obs)
            times[k] = time.perf_counter() - t
        self.reset()
        return float(np.median(times) * 1e6)

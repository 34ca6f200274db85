"""ONNX export and the deploy runtime: equal to SB3's deterministic actions, safe, fast, usable by the CLI."""

import importlib.util
import json
import subprocess
import sys

import numpy as np
import pytest

# looked up, not imported: only the exports need onnxscript, and a worker may run none
for _extra in ("stable_baselines3", "onnxruntime", "onnxscript"):
    if importlib.util.find_spec(_extra) is None:
        pytest.skip(f"{_extra} is not installed (the train and deploy extras)", allow_module_level=True)

from seat_env.agents.export import episode_inputs, export_policy, sb3_volts  # noqa: E402
from seat_env.agents.policy import PolicyAgent  # noqa: E402
from seat_env.cli import main  # noqa: E402
from seat_env.deploy import OnnxPolicy  # noqa: E402
from seat_env.errors import InputError  # noqa: E402

from conftest import ROOT  # noqa: E402

BEST = ROOT / "seat_env" / "agents" / "pretrained" / "best.zip"
pytestmark = pytest.mark.skipif(not BEST.exists(), reason="no shipped policy in this checkout")


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    out = tmp_path_factory.mktemp("export") / "best"
    info = export_policy(BEST, out)
    return out, info, PolicyAgent.load(BEST)


def test_onnx_equals_sb3_within_1e_5_volt_over_10000_real_observations(exported):
    out, info, agent = exported
    x = episode_inputs(agent, 10_000, seed=4242)
    assert x.shape == (10_000, 6) and np.ptp(x[:, 0]) > 1.0           # real, moving episodes
    ref = sb3_volts(agent, x)[:, 0]
    pol = OnnxPolicy(out)
    got = pol.act_batch(x)[:, 0]
    assert np.max(np.abs(got - ref)) < 1e-5
    assert 0.05 < np.mean(ref > 1.0) < 0.95                             # actions that switch, not a constant
    step = np.array([pol.act(o)[0] for o in x[:500]])                   # the one-step path (bound buffers)
    assert np.array_equal(step, got[:500])


def test_contract_and_checksum(exported, tmp_path):
    out, info, _ = exported
    c = json.loads((out / "policy.json").read_text())
    assert c["input"]["shape"] == ["batch", 6] and c["output"]["unit"] == "V" and c["output"]["range"] == [0.0, 10.0]
    assert [o["name"] for o in c["input"]["observation"]] == ["a_seat", "a_base", "x_rel", "v_rel", "v_abs", "u_prev"]
    assert c["control_hz"] == 100.0 and c["trained_on"]["plant"] == "paper" and len(c["sha256"]) == 64
    assert c["check"]["max_abs_error_v"] < 1e-5
    bad = tmp_path / "tampered"
    bad.mkdir()
    (bad / "policy.json").write_text((out / "policy.json").read_text())
    blob = bytearray((out / "policy.onnx").read_bytes())
    blob[-10] ^= 1
    (bad / "policy.onnx").write_bytes(bytes(blob))
    with pytest.raises(InputError, match="SHA-256 does not match"):
        OnnxPolicy(bad)
    with pytest.raises(InputError, match="not an exported policy"):
        OnnxPolicy(tmp_path)


def test_latency_per_action_is_below_50_us(exported):
    assert OnnxPolicy(exported[0]).latency_us(n=5000) < 50.0


def test_evaluate_takes_the_export_and_matches_the_zip(exported, tmp_path, capsys):
    out = exported[0]
    a, b = tmp_path / "onnx.json", tmp_path / "zip.json"
    args = ["--load", "90", "--rms", "1.36", "--duration", "6", "--seed", "3"]
    assert main(["evaluate", "--agent", str(out), *args, "--json", str(a)]) == 0
    assert main(["evaluate", "--agent", str(BEST), *args, "--json", str(b)]) == 0
    ra, rb = json.loads(a.read_text()), json.loads(b.read_text())
    assert ra["agent"]["agent"] == "onnx" and ra["rows"][0]["tfe"] == pytest.approx(rb["rows"][0]["tfe"], abs=1e-6)


def test_frame_stacked_policy_exports_with_its_history(tmp_path):
    """A policy with a 3-frame history: the runtime stacks as training and PolicyAgent do."""
    import gymnasium as gym
    from stable_baselines3 import PPO

    from seat_env.agents.policy import model_description, write_metadata

    class Spaces(gym.Env):
        observation_space = gym.spaces.Box(-np.inf, np.inf, (18,), np.float32)
        action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)

    model = PPO("MlpPolicy", Spaces(), policy_kwargs={"net_arch": [16]}, use_sde=True, seed=1, device="cpu")
    with __import__("torch").no_grad():
        model.policy.action_net.weight.mul_(40.0)                       # actions spread over the range
    zpath = tmp_path / "fs3.zip"
    model.save(str(zpath))
    meta = json.loads(__import__("zipfile").ZipFile(BEST).read("seat_env.json"))
    meta.update(frame_stack=3, model=model_description(model))
    write_metadata(zpath, meta)
    export_policy(zpath, tmp_path / "fs3")
    agent, pol = PolicyAgent.load(zpath), OnnxPolicy(tmp_path / "fs3")
    assert pol.frame_stack == 3
    x = episode_inputs(agent, 600, seed=5)
    assert x.shape == (600, 18) and np.array_equal(x[0, :6], x[0, 12:])  # episode start: first frame repeated
    ref = sb3_volts(agent, x)[:, 0]
    assert np.max(np.abs(pol.act_batch(x)[:, 0] - ref)) < 1e-5 and np.ptp(ref) > 1.0
    pol.reset()
    step = [pol.act(row[12:])[0] for row in x[:300]]                    # raw observations, one per step
    assert np.max(np.abs(np.array(step) - ref[:300])) < 1e-5


def test_an_export_is_not_replaced_without_overwrite(exported, tmp_path, capsys):
    """A second export into the same folder is refused in one line before any work, the
    files untouched; ``--overwrite`` replaces them (here with the same policy, byte for byte)."""
    from conftest import run_main

    out, _, _ = exported
    before = {n: (out / n).read_bytes() for n in ("policy.onnx", "policy.json")}
    with pytest.raises(InputError, match=r"holds policy.onnx and policy.json already \(--overwrite"):
        export_policy(BEST, out)
    bad = run_main(capsys, "export-policy", str(BEST), "--out", str(out))
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1 and "--overwrite" in bad.stderr
    assert {n: (out / n).read_bytes() for n in before} == before
    (tmp_path / "half").mkdir()
    (tmp_path / "half" / "policy.json").write_text("{}")
    with pytest.raises(InputError, match="holds policy.json already"):
        export_policy(BEST, tmp_path / "half")
    ok = run_main(capsys, "export-policy", str(BEST), "--out", str(out), "--overwrite")
    assert ok.returncode == 0 and (out / "policy.onnx").read_bytes() == before["policy.onnx"]


def test_import_seat_env_loads_neither_torch_nor_onnxruntime():
    code = "import sys, seat_env, seat_env.deploy; print(int('torch' in sys.modules), int('onnxruntime' in sys.modules))"
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert res.stdout.split() == ["0", "0"], res.stdout + res.stderr

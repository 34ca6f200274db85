"""Loading a policy never runs code from it: crafted zips against every command that takes one."""

import base64
import io
import json
import pickle
import shutil
import zipfile

import pytest

pytest.importorskip("stable_baselines3")

from seat_env.cli import main  # noqa: E402

from conftest import ROOT  # noqa: E402

BEST = ROOT / "seat_env" / "agents" / "pretrained" / "best.zip"
pytestmark = pytest.mark.skipif(not BEST.exists(), reason="no shipped policy in this checkout")


class WritesFile:
    """Unpickling this creates ``path`` (what a crafted policy file could do)."""

    def __init__(self, path):
        self.path = str(path)

    def __reduce__(self):
        return (open, (self.path, "w"))


def _rewrite(src, dst, replace=None, drop=()):
    with zipfile.ZipFile(src) as zi, zipfile.ZipFile(dst, "w") as zo:
        for info in zi.infolist():
            if info.filename in drop:
                continue
            zo.writestr(info.filename, (replace or {}).get(info.filename, zi.read(info.filename)))


def _evil_data(marker):
    data = json.loads(zipfile.ZipFile(BEST).read("data"))
    payload = base64.b64encode(pickle.dumps(WritesFile(marker))).decode()
    data["policy_class"] = {":type:": "<class 'abc.ABCMeta'>", ":serialized:": payload}
    data["observation_space"] = {":type:": "<class 'gymnasium.spaces.box.Box'>", ":serialized:": payload}
    return json.dumps(data).encode()


def _evil_pth(marker):
    import torch

    buf = io.BytesIO()
    torch.save({"mlp_extractor.policy_net.0.weight": WritesFile(marker)}, buf)
    return buf.getvalue()


@pytest.fixture()
def crafted(tmp_path):
    marker = tmp_path / "pwned"
    z = {"data": tmp_path / "evil-data.zip", "pth": tmp_path / "evil-pth.zip", "nometa": tmp_path / "nometa.zip"}
    _rewrite(BEST, z["data"], {"data": _evil_data(marker)})
    _rewrite(BEST, z["pth"], {"data": _evil_data(marker), "policy.pth": _evil_pth(marker)})
    _rewrite(BEST, z["nometa"], {"data": _evil_data(marker)}, drop=("seat_env.json",))
    return marker, z


def test_the_crafted_files_would_write_the_file(crafted, tmp_path):
    """Controls: the payloads work, SB3's own loader runs them, torch's full unpickler too."""
    import torch
    from stable_baselines3 import PPO

    marker, z = crafted
    try:
        PPO.load(str(z["data"]), device="cpu")
    except Exception:
        pass
    assert marker.exists()
    marker.unlink()
    with zipfile.ZipFile(z["pth"]) as zf:
        torch.load(io.BytesIO(zf.read("policy.pth")), weights_only=False)
    assert marker.exists()


def _commands(policy, tmp_path):
    return {
        "evaluate": ["evaluate", "--agent", policy, "--load", "55", "--rms", "1.36", "--duration", "3", "--seed", "1",
                     "--json", str(tmp_path / "e.json")],
        "benchmark controllers": ["benchmark", "controllers", "--policy", policy, "--seeds", "31001",
                                  "--duration", "3", "--json", str(tmp_path / "c.json")],
        "benchmark robustness": ["benchmark", "robustness", "--policy", policy, "--seeds", "31001", "--duration", "3",
                                 "--effects", "control_delay:delay_s=0.04", "--json", str(tmp_path / "r.json")],
        "export-policy": ["export-policy", policy, "--out", str(tmp_path / "export")],
        "train --warm-start": ["train", "--algo", "ppo", "--warm-start", policy, "--total-timesteps", "64",
                               "--n-envs", "1", "--no-progress", "--set", "hyper.n_steps=64",
                               "--set", "hyper.batch_size=64", "--set", "hyper.n_epochs=1",
                               "--set", "eval.duration_s=3", "--set", "eval.loads=[55.0]", "--set", "eval.rms=[1.36]",
                               "--logdir", str(tmp_path / "run")],
    }


@pytest.mark.parametrize("command", ["evaluate", "benchmark controllers", "benchmark robustness", "export-policy",
                                     "train --warm-start"])
def test_no_command_runs_code_from_a_policy_file(crafted, tmp_path, capsys, command):
    marker, z = crafted
    argv = _commands(str(z["data"]), tmp_path)[command]
    assert main(argv) == 0, capsys.readouterr().err
    assert not marker.exists()
    for kind, words in (("pth", "not plain tensors"), ("nometa", "no seat_env.json")):
        out = tmp_path / f"{kind}.json"
        argv = _commands(str(z[kind]), tmp_path)[command]
        argv[-1] = str(out)
        capsys.readouterr()
        assert main(argv) == 2
        err = capsys.readouterr().err.strip()
        assert words in err and len(err.splitlines()) == 1, err
        assert not marker.exists() and not out.exists()


def test_metadata_without_the_network_is_refused(tmp_path):
    from seat_env.agents.policy import PolicyAgent
    from seat_env.errors import InputError

    meta = json.loads(zipfile.ZipFile(BEST).read("seat_env.json"))
    del meta["model"]
    bad = tmp_path / "old.zip"
    _rewrite(BEST, bad, {"seat_env.json": json.dumps(meta).encode()})
    with pytest.raises(InputError, match="does not describe the network"):
        PolicyAgent.load(bad)
    ok = tmp_path / "copy.zip"
    shutil.copy(BEST, ok)
    assert PolicyAgent.load(ok).meta["model"]["policy"] == "MlpPolicy"


def test_resuming_a_run_never_runs_code_from_its_checkpoint(crafted, tmp_path, capsys):
    """``train --resume`` builds the model from the run's config and reads the
    checkpoint's tensors only (SB3's set_parameters, weights_only)."""
    from seat_env.agents.training import RUN_FILE, load_train_config

    marker, z = crafted
    cfg = load_train_config("ppo", None, ["hyper.n_steps=64", "hyper.batch_size=64", "hyper.n_epochs=1",
                                          "eval.duration_s=3", "eval.loads=[55.0]", "eval.rms=[1.36]"])
    steps = json.loads(zipfile.ZipFile(BEST).read("seat_env.json"))["timesteps"]
    for kind, code in (("data", 0), ("pth", 2)):
        run = tmp_path / f"run-{kind}"
        (run / "checkpoints").mkdir(parents=True)
        (run / RUN_FILE).write_text(json.dumps({"algo": "ppo", "name": kind, "total_timesteps": steps + 64,
                                                "n_envs": 1, "seed": 0, "config": cfg}))
        shutil.copy(z[kind], run / "checkpoints" / f"step-{steps}.zip")
        capsys.readouterr()
        assert main(["train", "--resume", str(run), "--no-progress"]) == code, capsys.readouterr().err
        assert not marker.exists()
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "cannot resume" in err[0], err


@pytest.mark.parametrize("change, needle", [
    ({"frame_stack": "x"}, "frame_stack must be a whole number >= 1, got 'x'"),
    ({"obs_scale": [1, 2]}, r"obs_scale must list 6 positive numbers, got \[1, 2\]"),
    ({"u_min": 10.0, "u_max": 0.0}, r"u_max \(0 V\) must be above u_min \(10 V\)"),
])
def test_metadata_of_the_wrong_kind_is_one_line(tmp_path, change, needle):
    from seat_env.agents.policy import PolicyAgent
    from seat_env.errors import InputError

    meta = {**json.loads(zipfile.ZipFile(BEST).read("seat_env.json")), **change}
    bad = tmp_path / "bad.zip"
    _rewrite(BEST, bad, {"seat_env.json": json.dumps(meta).encode()})
    with pytest.raises(InputError, match=needle):
        PolicyAgent.load(bad)

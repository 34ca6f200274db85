"""The source layout is the wheel's: the agents are the package seat_env.agents (with
their pretrained policies), nothing imports a top-level "agents", and there is no
interpreter-start hook."""

import re
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_nothing_imports_a_top_level_agents_package():
    import seat_env.agents

    assert Path(seat_env.agents.__file__).parent == ROOT / "seat_env" / "agents"
    assert (seat_env.agents.PRETRAINED / "best.zip").is_file()
    pattern = re.compile(r"^\s*(from agents[. ]|import agents\b)", re.M)
    offenders = [str(p.relative_to(ROOT)) for d in ("seat_env", "tests") for p in (ROOT / d).rglob("*.py")
                 if pattern.search(p.read_text())]
    assert offenders == [], f"import agents directly (the wheel has no top-level agents): {offenders}"


def test_no_interpreter_start_hook_is_shipped():
    text = (ROOT / "pyproject.toml").read_text()
    assert ".pth" not in text and "gym_hook" not in text
    assert not list(ROOT.glob("*.pth")) and not (ROOT / "_seat_env_gym_hook.py").exists()


@pytest.mark.slow
def test_wheel_has_no_top_level_agents_and_works(tmp_path):
    pip = [sys.executable, "-m", "pip"]
    subprocess.run(pip + ["wheel", "--no-deps", "-q", "-w", str(tmp_path / "dist"), str(ROOT)], check=True)
    wheel = next((tmp_path / "dist").glob("seat_env-*.whl"))
    names = zipfile.ZipFile(wheel).namelist()
    tops = {n.split("/")[0] for n in names}
    assert "agents" not in tops and "seat_env" in tops and not any(n.endswith(".pth") for n in names)
    assert "seat_env/agents/training/run.py" in names and "seat_env/configs/plant/paper.yaml" in names
    shipped = {p.name for p in (ROOT / "seat_env" / "schemas").glob("*.schema.json")}
    assert shipped and {n.rsplit("/", 1)[1] for n in names if n.startswith("seat_env/schemas/")} >= shipped
    for f in ("best.zip", "robust.zip", "MODEL_CARD.md", "ROBUST_MODEL_CARD.md"):
        member = f"seat_env/agents/pretrained/{f}"
        assert zipfile.ZipFile(wheel).read(member) == (ROOT / member).read_bytes()
    target = tmp_path / "site"
    subprocess.run(pip + ["install", "--no-deps", "-q", "--target", str(target), str(wheel)], check=True)
    code = ("import seat_env.cli as c; c.build_parser(); import seat_env.agents.training as t; "
            "from seat_env.agents import PRETRAINED; print(t.__file__, PRETRAINED)")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path,
                         env={"PYTHONPATH": str(target), "PATH": "/usr/bin:/bin"})
    assert res.returncode == 0 and res.stdout.startswith(str(target)), res.stderr

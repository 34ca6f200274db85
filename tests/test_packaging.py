"""The wheel installs the repository's agents/ folder as seat_env.agents, never as a
top-level "agents" package; the code reaches it through seat_env._agents."""

import re
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_code_outside_agents_imports_agents_through_the_shim():
    from seat_env._agents import AGENTS_PACKAGE, agents_module

    assert AGENTS_PACKAGE == "agents" and agents_module("train").__name__ == "agents.train"
    pattern = re.compile(r"^\s*(from agents[. ]|import agents\b)", re.M)
    offenders = [str(p.relative_to(ROOT)) for d in ("seat_env", "agents") for p in (ROOT / d).rglob("*.py")
                 if pattern.search(p.read_text())]
    assert offenders == [], f"import agents directly (breaks the wheel): {offenders}"


@pytest.mark.slow
def test_wheel_has_no_top_level_agents_and_works(tmp_path):
    pip = [sys.executable, "-m", "pip"]
    subprocess.run(pip + ["wheel", "--no-deps", "-q", "-w", str(tmp_path / "dist"), str(ROOT)], check=True)
    wheel = next((tmp_path / "dist").glob("seat_env-*.whl"))
    tops = {n.split("/")[0] for n in zipfile.ZipFile(wheel).namelist()}
    assert "agents" not in tops and "seat_env" in tops
    assert "seat_env/agents/train.py" in zipfile.ZipFile(wheel).namelist()
    target = tmp_path / "site"
    subprocess.run(pip + ["install", "--no-deps", "-q", "--target", str(target), str(wheel)], check=True)
    code = ("import seat_env._agents as A; assert A.AGENTS_PACKAGE == 'seat_env.agents'; "
            "import seat_env.cli as c; c.build_parser(); print(A.agents_module('train').__file__)")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path,
                         env={"PYTHONPATH": str(target), "PATH": "/usr/bin:/bin"})
    assert res.returncode == 0 and res.stdout.startswith(str(target)), res.stderr

"""The package's layers (pyproject.toml, [tool.importlinter]): core < tools < cli, no
cycles; grimp reads every import, the ones inside functions too."""

import subprocess
import sys
from pathlib import Path

import grimp

ROOT = Path(__file__).resolve().parents[1]


def test_import_contracts_are_kept():
    exe = Path(sys.executable).with_name("lint-imports")
    res = subprocess.run([str(exe), "--no-cache", "--config", str(ROOT / "pyproject.toml")], cwd=ROOT,
                         capture_output=True, text=True)
    assert res.returncode == 0, res.stdout[-4000:] + res.stderr[-2000:]
    assert "Contracts: 2 kept, 0 broken." in res.stdout


def test_the_graph_sees_imports_inside_functions():
    graph = grimp.build_graph("seat_env", cache_dir=None)
    # both are imported only inside a function
    assert graph.direct_import_exists(importer="seat_env.cli.simulate", imported="seat_env.simulate")
    assert graph.direct_import_exists(importer="seat_env.benchmark.front", imported="seat_env.agents.registry")

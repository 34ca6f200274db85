"""``seat-env sweep``: seed / hyper-parameter sweeps of train on Ray Tune
(:mod:`seat_env.sweep.driver`)."""

from __future__ import annotations

import argparse
import shlex
import sys
from typing import Sequence

from . import options as o


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "sweep", help="seed / hyper-parameter sweeps of train on Ray Tune",
        description="Train many trials of configs/sweep/CONFIG.yaml on Ray Tune (a local Ray, or a cluster at "
                    "--address), each scored against the envelope of the causal fronts on the validation seeds; writes "
                    "DIR/results.csv, results.json, best.zip, best.md.")
    p.add_argument("config", metavar="CONFIG.yaml", help="a sweep config (path, or a name in configs/sweep)")
    p.add_argument("--trials", type=o.whole(1), help="trials (seeds) per setting, overriding the config")
    p.add_argument("--total-timesteps", type=o.whole(1), help="timesteps per trial, overriding the config")
    p.add_argument("--address", help="join this running Ray cluster: auto (RAY_ADDRESS, else the latest ray start "
                                     "here), HOST:PORT or ray://HOST:10001; default: a local Ray for this run only, "
                                     "whatever else runs on the machine")
    p.add_argument("--num-cpus", type=o.whole(1), help="CPUs of the local Ray (default: all)")
    p.add_argument("--out", metavar="DIR", help="output folder (default runs/sweeps/<config name>)")
    p.add_argument("--resume", action="store_true", help="continue the sweep in --out: only unfinished trials run")
    o.add_quiet(p, "no progress output (Tune's status, the front's line)")
    p.set_defaults(func=run)
    return p


def run(a: argparse.Namespace) -> int:
    from ..sweep.driver import run_sweep

    argv: Sequence[str] = sys.argv[1:] if sys.argv and sys.argv[0].endswith("seat-env") else []
    command = "seat-env " + " ".join(shlex.quote(x) for x in argv) if argv else f"seat-env sweep {a.config}"
    record, ended = run_sweep(a.config, a.trials, a.total_timesteps, a.address, a.num_cpus, a.out, a.resume,
                              progress=not a.quiet, command=command,
                              on_connect=lambda info: print(info.line(), flush=True))
    print(record["summary_table"])
    done = sum(r["status"] == "done" for r in record["trials"])
    print(f"{done} of {len(record['trials'])} trials done; wrote {record['out']}/results.csv, results.json"
          + (", best.zip, best.md" if record["best"] else "") + f"; TensorBoard: tensorboard --logdir {record['out']}")
    if not ended:
        print(f"seat-env: interrupted; continue with: seat-env sweep {a.config} --out {record['out']} --resume",
              file=sys.stderr)
        return 130
    return 0

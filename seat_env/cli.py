"""``seat-env``: the command line. Thin: parse, call the library, print.

Bad input ends with one line on stderr (``seat-env: error: ...``) and exit code 2;
nothing is written then.
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from pathlib import Path
from typing import Sequence

from .atomic import check_target, write_json
from .errors import InputError, SeatEnvError


# ----------------------------------------------------------------------------- helpers

def _floats(text: str) -> list[float]:
    try:
        vals = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}") from None
    if not vals:
        raise argparse.ArgumentTypeError("expected at least one number")
    return vals


def _number(text: str, ok, what: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (ok(v) and v not in (float("inf"), float("-inf"))):
        raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}")
    return v


def _positive(text: str) -> float:
    return _number(text, lambda v: v > 0, "a positive number")


def _non_negative(text: str) -> float:
    return _number(text, lambda v: v >= 0, "a number >= 0")


def _finite(text: str) -> float:
    return _number(text, lambda v: v == v, "a finite number")


def _seed(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 0, got {text!r}") from None
    if not 0 <= v < 2 ** 63:
        raise argparse.ArgumentTypeError(f"expected a seed between 0 and 2**63 - 1, got {text!r}")
    return v


def _seeds(text: str) -> list[int]:
    out: list[int] = []
    try:
        for part in text.split(","):
            part = part.strip()
            if "-" in part[1:]:
                a, b = part.split("-", 1)
                out.extend(range(int(a), int(b) + 1))
            elif part:
                out.append(int(part))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected seeds like 1,2,5-9, got {text!r}") from None
    if not out:
        raise argparse.ArgumentTypeError("expected at least one seed")
    if any(not 0 <= s < 2 ** 63 for s in out):
        raise argparse.ArgumentTypeError(f"seeds must be between 0 and 2**63 - 1, got {text!r}")
    return out


def _list(text: str | None, sep: str) -> list[str]:
    return [t.strip() for t in (text or "").split(sep) if t.strip()]


def _effects(items: Sequence[str] | None) -> dict[str, dict[str, float]]:
    from .plant.effects import parse_effect_spec

    effects: dict[str, dict[str, float]] = {}
    for item in items or []:
        name, values = parse_effect_spec(item)
        if name in effects:
            raise InputError(f"--effect {name!r} given twice")
        effects[name] = values
    return effects


def _plant(name: str, effects: dict | None = None, allow_out_of_range: bool = False):
    from .params import check_effect_ranges, load_params
    from .plant.effects import apply_effects

    params = apply_effects(load_params(name, allow_out_of_range=allow_out_of_range), effects)
    check_effect_ranges(params, "--effect", allow_out_of_range)
    return params


def _check_samples(n_samples: float, what: str, hint: str) -> None:
    from .memory import RUN_BYTES_PER_SAMPLE, check_memory

    check_memory(n_samples * RUN_BYTES_PER_SAMPLE, what, hint)


# ----------------------------------------------------------------------------- commands

def cmd_simulate(a: argparse.Namespace) -> int:
    from .excitation import white_noise
    from .runs import write_run
    from .simulate import Controller, Setup, simulate

    from .runs import check_run_name

    effects = _effects(a.effect)
    params = _plant(a.plant, effects, a.allow_out_of_range)
    out = check_target(a.out, "--out", folder=True)
    name = a.name or f"{a.controller}-{a.load:g}kg-{a.rms:g}ms2-s{a.seed}"
    check_run_name(out, name, a.overwrite)
    _check_samples(a.duration * a.fs, f"simulate: --duration {a.duration:g} s at --fs {a.fs:g} Hz",
                   "shorten --duration or lower --fs")
    if a.controller == "constant":
        if a.u is not None and not params.u_min <= a.u <= params.u_max:
            raise InputError(f"--u {a.u:g} V is outside the plant's driver range {params.u_min:g}-"
                             f"{params.u_max:g} V")
        ctrl = Controller("constant", u=params.u_min if a.u is None else a.u)
    else:
        if a.u is not None:
            raise InputError("--u applies to --controller constant only")
        ctrl = Controller("skyhook", g_sky=a.g_sky)
    exc = white_noise(a.rms, a.duration, a.fs, seed=a.seed)
    notes = f"seat-env simulate, plant {a.plant}" + (f", effects {json.dumps(effects)}" if effects else "")
    run = simulate(params, a.load, exc, ctrl, Setup(fs=a.fs, control_hz=a.control_hz), name=name, notes=notes)
    run.meta["excitation"].update({"kind": "white-noise", "band_hz": [0.5, 10.0], "seed": a.seed})
    stem = write_run(run, out, overwrite=a.overwrite)
    from .metrics import criteria

    c = criteria(run.a_base, run.a_seat, run.x_rel, run.fs)
    print(f"{stem}.csv: {run.t.size} samples at {run.fs:g} Hz, TFE {c.tfe:.3f}, s_tx {c.s_tx_mm:.1f} mm")
    return 0


def cmd_replay(a: argparse.Namespace) -> int:
    from .runs import check_run_name, read_run, run_stem, write_run
    from .simulate import replay

    params = _plant(a.plant, _effects(a.effect), a.allow_out_of_range)
    out = check_target(a.out, "--out", folder=True)
    src = run_stem(Path(a.run).resolve())
    if out.resolve() == src.parent:
        raise InputError(f"{a.out}: --out is the run's own folder; the replay would overwrite {src.name}.csv")
    check_run_name(out, src.name, a.overwrite)
    run = read_run(a.run)
    _check_samples(run.t.size, f"replay of {run.label()} ({run.t.size} samples)",
                   "replay a shorter run (split its CSV)")
    model = replay(params, run)
    stem = write_run(model, out, overwrite=a.overwrite)
    from .metrics import criteria

    cm = criteria(run.a_base, run.a_seat, run.x_rel, run.fs)
    cs = criteria(model.a_base, model.a_seat, model.x_rel, model.fs)
    print(f"{stem}.csv: model TFE {cs.tfe:.3f} s_tx {cs.s_tx_mm:.1f} mm "
          f"(measured TFE {cm.tfe:.3f} s_tx {cm.s_tx_mm:.1f} mm)")
    return 0


def cmd_benchmark(a: argparse.Namespace) -> int:
    check_target(a.json, "--json")
    if a.which == "paper":
        from .benchmark.paper import BENCH_DURATION_S, BENCH_SEEDS, format_table, run_paper_benchmark

        seeds, duration = a.seeds or BENCH_SEEDS, a.duration or BENCH_DURATION_S
        _check_samples(3 * len(seeds) * duration * 1000.0, f"benchmark paper: {len(seeds)} seeds x 3 intensities "
                       f"x {duration:g} s batched", "shorten --duration or give fewer --seeds")
        result = run_paper_benchmark(a.plant, a.passive, seeds, duration)
        print(format_table(result))
    elif a.which == "robustness":
        from .benchmark.robustness import format_robustness, plants_from, plot_robustness, run_robustness
        from .params import load_params

        if not a.policy:
            raise InputError("benchmark robustness needs --policy (a policy .zip or an exported folder)")
        if a.plot:
            check_target(a.plot, "--plot")
        plants = plants_from(load_params(a.plant), _list(a.plants, ","), _list(a.effects, ";"))
        policies = _list(a.policy, ",")
        result = run_robustness(policies if len(policies) > 1 else policies[0], plant=a.plant, plants=plants,
                                seeds=a.seeds, duration_s=a.duration)
        each = result.get("results", [result])
        print("\n\n".join(format_robustness(r) for r in each))
        if a.plot:
            plot_robustness(each[0], a.plot)
    else:
        from .benchmark.controllers import format_front, run_controller_benchmark

        if a.plot:
            check_target(a.plot, "--plot")
        result = run_controller_benchmark(policy=a.policy, plant=a.plant, seeds=a.seeds,
                                          duration_s=a.duration, plot=a.plot, limit=a.limit)
        print(format_front(result))
    if a.json:
        write_json(a.json, result)
    return 0


def cmd_export_policy(a: argparse.Namespace) -> int:
    from ._agents import agents_module
    from .deploy import OnnxPolicy

    export_policy = agents_module("export").export_policy

    info = export_policy(a.policy, a.out)
    us = OnnxPolicy(a.out).latency_us()
    print(f"{a.out}/policy.onnx + policy.json: {info['input']['shape'][1]} inputs (frame stack "
          f"{info['input']['frame_stack']}) -> volts in [{info['output']['range'][0]:g}, {info['output']['range'][1]:g}] "
          f"at {info['control_hz']:g} Hz; max |ONNX - SB3| {info['check']['max_abs_error_v']:.1e} V over "
          f"{info['check']['observations']} observations; sha256 {info['sha256'][:16]}...")
    print(f"latency per action (OnnxPolicy.act, one thread, median of 20000): {us:.1f} us")
    return 0


def cmd_evaluate(a: argparse.Namespace) -> int:
    from ._agents import agents_module

    load_agent, evaluate = agents_module("base").load_agent, agents_module("evaluate").evaluate

    check_target(a.json, "--json")
    effects = _effects(a.effect)
    model = _plant(a.plant)
    from .params import check_effect_ranges
    from .plant.effects import apply_effects

    check_effect_ranges(apply_effects(model, effects), "--effect", a.allow_out_of_range)
    _check_samples(a.duration * 1000.0 * len(a.rms), f"evaluate: --duration {a.duration:g} s x {len(a.rms)} --rms",
                   "shorten --duration or give fewer --rms")
    if a.agent != "constant" and a.u is not None:
        raise InputError("--u applies to --agent constant only")
    if a.agent not in ("skyhook", "guard") and a.g_sky is not None:
        raise InputError("--g-sky applies to --agent skyhook or guard only")
    agent = load_agent(a.agent, model, u=a.u, g_sky=a.g_sky, x_guard=a.x_guard)
    rows = evaluate(agent, a.load, a.rms, a.duration, a.seed, plant=model, effects=effects)
    result = {"agent": agent.describe(), "load_kg": a.load, "duration_s": a.duration, "seed": a.seed,
              "plant": a.plant, "effects": effects, "rows": rows}
    for r in rows:
        print(f"rms {r['rms_ms2']:.2f} m/s^2: TFE {r['tfe']:.3f}  s_tx {r['s_tx_mm']:.1f} mm  "
              f"mean reward {r['mean_reward']:.4f}")
    if a.json:
        write_json(a.json, result)
    return 0


def cmd_bench(a: argparse.Namespace) -> int:
    check_target(a.json, "--json")
    if a.which == "accuracy":
        from .benchmark.accuracy import format_accuracy, run_accuracy

        result = run_accuracy(duration_s=a.duration, progress=True)
        print(format_accuracy(result))
    else:
        from .benchmark.speed import format_speed, run_speed

        result = run_speed(quick=a.quick)
        print(format_speed(result))
    if a.json:
        write_json(a.json, result)
    return 0


def cmd_calibrate(a: argparse.Namespace) -> int:
    from . import calibrate

    if a.out:
        check_target(a.out, "--out")
    start = a.start or ("paper" if a.target == "paper" else "passive")
    n_seeds = len(a.seeds or calibrate.CAL_SEEDS)
    _check_samples(3 * n_seeds * a.duration * 1000.0, f"calibrate: {n_seeds} seeds x 3 intensities x "
                   f"{a.duration:g} s batched", "shorten --duration or give fewer --seeds")

    def progress(n: int, best: float) -> None:
        if n % 20 == 0:
            print(f"  {n} evaluations, best cost {best:.3f}", file=sys.stderr, flush=True)

    report = calibrate.run(a.target, start, a.out, a.seeds or calibrate.CAL_SEEDS, a.duration, a.maxiter,
                           progress)
    for r, tfe, stx in zip(report["results"], report["paper"]["tfe"], report["paper"]["s_tx_mm"]):
        print(f"rms {r['rms_ms2']:.2f}: TFE {r['tfe']:.3f} (paper {tfe:.3f})  s_tx {r['s_tx_mm']:.1f} mm "
              f"(paper {stx:.1f})")
    print("fitted: " + ", ".join(f"{k}={v:.6g}" for k, v in report["params"].items()))
    if a.out:
        print(f"written to {a.out}")
    return 0


def cmd_train(a: argparse.Namespace) -> int:
    from ._agents import agents_module

    return agents_module("train").run_from_args(a)


def cmd_demo(a: argparse.Namespace) -> int:
    from .benchmark.paper import format_table, run_paper_benchmark
    from .excitation import white_noise
    from .metrics import criteria
    from .params import load_params
    from .runs import write_run
    from .simulate import Controller, simulate

    out = check_target(a.out, "--out", folder=True)
    params = load_params("paper")
    print("1. Simulating 60 s of the paper's seat (55 kg, sky-hook, 1.36 m/s^2) ...")
    run = simulate(params, 55.0, white_noise(1.36, 60.0, 1000.0, seed=7), Controller("skyhook"),
                   name="demo-skyhook-55kg")
    stem = write_run(run, out, overwrite=True)  # the demo's own folder: a second make demo replaces it
    c = criteria(run.a_base, run.a_seat, run.x_rel, run.fs)
    print(f"   wrote {stem}.csv/.json: TFE {c.tfe:.3f}, s_tx {c.s_tx_mm:.1f} mm")
    print("2. The paper benchmark (Tables 2 and 3) ...")
    result = run_paper_benchmark()
    print(format_table(result))
    write_json(out / "benchmark-paper.json", result)
    print(f"   wrote {out / 'benchmark-paper.json'}")
    return 0


# ----------------------------------------------------------------------------- parser

class _Parser(argparse.ArgumentParser):
    """argparse, with usage errors on one line (and a pointer to --help)."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    ap = _Parser(prog="seat-env", description="Semi-active MR-damper seat suspension: "
                                 "simulate, replay, benchmark, evaluate, train, diagnose.")
    from . import __version__

    ap.add_argument("--version", action="version", version=f"seat-env {__version__}")
    sub = ap.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    p = sub.add_parser("simulate", help="write a measured run of the model",
                       description="Simulate the model closed loop and write NAME.csv + NAME.json.")
    p.add_argument("--plant", default="paper", help="plant preset or YAML (default: paper)")
    p.add_argument("--load", type=_non_negative, required=True, metavar="KG", help="load on the seat, kg")
    p.add_argument("--controller", choices=("constant", "skyhook"), required=True)
    p.add_argument("--u", type=_finite, help="voltage of --controller constant, V (default u_min)")
    p.add_argument("--g-sky", type=_non_negative, help="sky-hook gain, V s/m (default: the preset's)")
    p.add_argument("--rms", type=_positive, required=True, help="base RMS acceleration, m/s^2")
    p.add_argument("--duration", type=_positive, required=True, metavar="S", help="seconds")
    p.add_argument("--seed", type=_seed, required=True, help="excitation seed (>= 0)")
    p.add_argument("--out", required=True, metavar="DIR", help="folder for the run")
    p.add_argument("--name", help="run name (file stem)")
    p.add_argument("--fs", type=_positive, default=1000.0, help="sample rate, Hz (default 1000)")
    p.add_argument("--control-hz", type=_positive, help="controller rate, Hz (default: every sample)")
    p.add_argument("--effect", action="append", metavar="NAME:key=value,...",
                   help="switch an effect on in the simulated plant (repeatable)")
    p.add_argument("--allow-out-of-range", action="store_true",
                   help="accept effect values outside the catalogue's documented ranges")
    p.add_argument("--overwrite", action="store_true", help="replace an existing run of the same name")
    p.set_defaults(func=cmd_simulate)

    p = sub.add_parser("replay", help="replay a measured run through the model",
                       description="Drive the model open loop with a run's a_base and recorded u, from rest; "
                                   "write the model's run (same stem, same format).")
    p.add_argument("run", metavar="RUN.csv")
    p.add_argument("--plant", default="paper")
    p.add_argument("--out", required=True, metavar="DIR")
    p.add_argument("--effect", action="append", metavar="NAME:key=value,...")
    p.add_argument("--allow-out-of-range", action="store_true",
                   help="accept effect values outside the catalogue's documented ranges")
    p.add_argument("--overwrite", action="store_true", help="replace an existing run of the same name")
    p.set_defaults(func=cmd_replay)

    p = sub.add_parser("benchmark", help="paper tables, the controller front, robustness on other plants",
                       description="paper: the model against Tables 2 and 3. controllers: the TFE-stroke fronts "
                                   "of every causal controller family, their envelope, the clairvoyant limit and a "
                                   "policy's margins with 95 % intervals. robustness: a policy's margin over the "
                                   "envelope recomputed on other plants.")
    p.add_argument("which", choices=("paper", "controllers", "robustness"))
    p.add_argument("--json", metavar="OUT")
    p.add_argument("--plant", default="paper")
    p.add_argument("--passive", default="passive", help="passive preset for table3-passive")
    p.add_argument("--seeds", type=_seeds, help="excitation seeds, e.g. 101-105 (default: paper 101-105; "
                   "controllers and robustness 31001-31008)")
    p.add_argument("--duration", type=_positive, help="seconds per run (default 120)")
    p.add_argument("--policy", help="(controllers, robustness) an SB3 policy .zip or an exported policy DIR; "
                   "(robustness) several, comma-separated, share the fronts")
    p.add_argument("--plot", metavar="OUT.png", help="(controllers) TFE-versus-stroke plot; (robustness) margins")
    p.add_argument("--plants", metavar="A.yaml,B.yaml", help="(robustness) plant files to test on, beside the nominal")
    p.add_argument("--effects", metavar="SPEC;SPEC", help="(robustness) one plant per effect spec "
                   "NAME:key=value,... (as simulate --effect); default: each catalogue effect at its typical value")
    p.add_argument("--limit", choices=("cached", "compute", "off"), default="cached",
                   help="(controllers) the clairvoyant limit: from the cache (the nominal plant's ships), computed "
                        "and cached where missing (hours of CPU), or off")
    p.set_defaults(func=cmd_benchmark)

    p = sub.add_parser("evaluate", help="TFE, s_tx and reward of an agent",
                       description="Evaluate an agent on SeatSuspension-v0 at one load and several intensities.")
    p.add_argument("--agent", required=True, help="constant | skyhook | guard | add | sh-add | groundhook | hybrid | "
                                                  "lqg | mpc (settings: NAME:key=value,..., docs/baselines.md) | "
                                                  "PATH.zip (SB3 policy) | DIR (seat-env export-policy)")
    p.add_argument("--u", type=_finite, help="voltage of --agent constant, V")
    p.add_argument("--g-sky", type=_non_negative, help="sky-hook gain, V s/m (default: the preset's)")
    p.add_argument("--x-guard", type=_positive, help="stroke-guard threshold, m")
    p.add_argument("--load", type=_non_negative, required=True, metavar="KG")
    p.add_argument("--rms", type=_floats, required=True, metavar="R1,R2,...")
    p.add_argument("--duration", type=_positive, required=True, metavar="S")
    p.add_argument("--seed", type=_seed, required=True)
    p.add_argument("--json", metavar="OUT")
    p.add_argument("--plant", default="paper", help="the model preset the agent and env use")
    p.add_argument("--effect", action="append", metavar="NAME:key=value,...",
                   help="evaluate on an augmented plant (the agent still reads the preset)")
    p.add_argument("--allow-out-of-range", action="store_true",
                   help="accept effect values outside the catalogue's documented ranges")
    p.set_defaults(func=cmd_evaluate)

    p = sub.add_parser("bench", help="speed and integration-accuracy benchmarks",
                       description="speed: figures measured in this process against references measured in the "
                       "same run. accuracy: the internal step's TFE and s_tx errors over the operating envelope "
                       "against a 20 kHz reference.")
    p.add_argument("which", choices=("speed", "accuracy"))
    p.add_argument("--quick", action="store_true", help="(speed) shorter timing windows")
    p.add_argument("--duration", type=_positive, default=30.0, help="(accuracy) seconds per run (default 30)")
    p.add_argument("--json", metavar="OUT")
    p.set_defaults(func=cmd_bench)

    p = sub.add_parser("calibrate", help="calibrate a plant preset against the paper",
                       description="Fit the parameters the paper leaves out (see seat_env/calibrate.py).")
    p.add_argument("--target", choices=("paper", "passive"), required=True)
    p.add_argument("--start", help="preset to start from (default: the target's own preset)")
    p.add_argument("--out", help="YAML to write (default: print only)")
    p.add_argument("--seeds", type=_seeds, help="calibration seeds (default 11-18)")
    p.add_argument("--duration", type=_positive, default=120.0)
    p.add_argument("--maxiter", type=int, default=600, help="objective evaluations")
    p.set_defaults(func=cmd_calibrate)

    p = sub.add_parser("train", help="train an RL damper policy (Stable-Baselines3)",
                       description="Train PPO, SAC or TD3 on the native vector env; TensorBoard logs, "
                                   "checkpoints and the final model under runs/<name>/.")
    from ._agents import agents_module

    agents_module("train").add_arguments(p)
    p.set_defaults(func=cmd_train)

    from .damper_fit import add_parser as add_fit_damper
    from .diagnosis.cli import add_parser as add_diagnose

    add_diagnose(sub)
    add_fit_damper(sub)

    from .sweep.driver import add_parser as add_sweep

    add_sweep(sub)

    p = sub.add_parser("export-policy", help="export a policy to ONNX for a stand controller",
                       description="Write DIR/policy.onnx (raw observation -> volts, deterministic actor) and "
                                   "DIR/policy.json (the contract); run it with seat_env.deploy.OnnxPolicy.")
    p.add_argument("policy", metavar="P.zip", help="a policy trained by seat-env train")
    p.add_argument("--out", required=True, metavar="DIR")
    p.set_defaults(func=cmd_export_policy)

    p = sub.add_parser("demo", help="simulate a run and print the paper benchmark",
                       description="The main job: simulate a sky-hook run, run the paper benchmark, print the table.")
    p.add_argument("--out", default="out/demo", metavar="DIR")
    p.set_defaults(func=cmd_demo)

    return ap


def main(argv: Sequence[str] | None = None) -> int:
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
    except KeyboardInterrupt:
        print("seat-env: interrupted", file=sys.stderr)
        return 130
    return run_command(args)


#: What to change when a command runs out of memory.
MEMORY_HINTS = {"simulate": "shorten --duration or lower --fs", "replay": "replay a shorter run (split its CSV)",
                "evaluate": "shorten --duration or give fewer --rms", "benchmark": "shorten --duration or give "
                "fewer --seeds", "calibrate": "shorten --duration or give fewer --seeds", "train": "lower --n-envs",
                "diagnose": "use fewer or shorter runs, or --workers 1", "fit-damper": "use a shorter record"}


def run_command(args: argparse.Namespace) -> int:
    """Run a parsed command with the project's error convention: bad input, an
    unwritable path or too little memory is one line on stderr and exit 2."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            code = args.func(args)
        except SeatEnvError as exc:
            _print_warnings(caught)
            print(f"seat-env: error: {one_line(str(exc))}", file=sys.stderr)
            return 2
        except MemoryError:
            _print_warnings(caught)
            hint = MEMORY_HINTS.get(getattr(args, "command", None), "a smaller job")
            print(f"seat-env: error: not enough memory for this job ({hint})", file=sys.stderr)
            return 2
        except OSError as exc:
            if isinstance(exc, BrokenPipeError):  # e.g. `seat-env benchmark paper | head`
                sys.stderr.close()
                return 0
            _print_warnings(caught)
            where = f"{exc.filename}: " if exc.filename else ""
            print(f"seat-env: error: {where}{exc.strerror or exc}", file=sys.stderr)
            return 2
        except KeyboardInterrupt:
            print("seat-env: interrupted", file=sys.stderr)
            return 130
    _print_warnings(caught)
    return code


def one_line(text: str, limit: int = 600) -> str:
    """A message on one line, at most ``limit`` characters."""
    text = " ".join(text.split())
    return text if len(text) <= limit else text[:limit - 3] + "..."


def _print_warnings(caught) -> None:
    from .runs import RunWarning

    for w in caught:
        if issubclass(w.category, RunWarning):
            print(f"seat-env: warning: {one_line(str(w.message))}", file=sys.stderr)


if __name__ == "__main__":
    sys.exit(main())

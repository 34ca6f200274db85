"""``seat-env benchmark``: the paper's tables, the controller front, robustness on
other plants, and the speed and integration-accuracy benchmarks."""

from __future__ import annotations

import argparse

from ..atomic import check_target, write_json
from ..errors import InputError
from . import options as o

HINT = "shorten --duration or give fewer --seeds"
WHICH = ("paper", "controllers", "robustness", "speed", "accuracy")
#: Seconds per run of ``benchmark accuracy`` when --duration is not given.
ACCURACY_DURATION_S = 30.0


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "benchmark", help="paper tables, the controller front, robustness, speed and accuracy",
        description="paper: the model against Tables 2 and 3. controllers: the TFE-stroke fronts of every "
                    "causal controller family, their envelope, the clairvoyant limit and a policy's margins with "
                    "95 % intervals. robustness: a policy's margin over the envelope recomputed on other plants. "
                    "speed: figures measured in this process against references "
                    "measured in the same run. accuracy: the internal step's TFE and s_tx errors over the "
                    "operating envelope against a 20 kHz reference.")
    p.add_argument("which", choices=WHICH)
    o.add_json(p)
    o.add_plant(p, help=None, effects=False)
    p.add_argument("--passive", default="passive", help="passive preset for table3-passive")
    o.add_seeds(p, "excitation seeds, e.g. 101-105 (default: paper 101-105; controllers and robustness "
                   "31001-31008)")
    o.add_duration(p, "seconds per run (default 120; accuracy: 30)")
    p.add_argument("--policy", help="(controllers, robustness) an SB3 policy .zip or an exported policy DIR; "
                   "(robustness) several, comma-separated, share the fronts")
    o.add_plot(p, "(controllers) TFE-versus-stroke plot; (robustness) margins")
    p.add_argument("--plants", metavar="A.yaml,B.yaml", help="(robustness) plant files to test on, beside the nominal")
    p.add_argument("--effects", metavar="SPEC;SPEC", help="(robustness) one plant per effect spec "
                   "NAME:key=value,... (as simulate --effect); default: each catalogue effect at its typical value")
    p.add_argument("--limit", choices=("cached", "compute", "off"), default="cached",
                   help="(controllers) the clairvoyant limit: from the cache (the nominal plant's ships), computed "
                        "and cached where missing (hours of CPU), or off")
    p.add_argument("--quick", action="store_true", help="(speed) shorter timing windows")
    o.add_quiet(p, "(controllers, robustness, accuracy) no progress output")
    p.set_defaults(func=run, memory_hint=HINT)
    return p


def paper(a: argparse.Namespace) -> dict:
    from ..benchmark.paper import BENCH_DURATION_S, BENCH_SEEDS, format_table, run_paper_benchmark

    seeds, duration = a.seeds or BENCH_SEEDS, a.duration or BENCH_DURATION_S
    o.check_samples(3 * len(seeds) * duration * 1000.0, f"benchmark paper: {len(seeds)} seeds x 3 intensities "
                    f"x {duration:g} s batched", HINT)
    result = run_paper_benchmark(a.plant, a.passive, seeds, duration)
    print(format_table(result))
    return result


def robustness(a: argparse.Namespace) -> dict:
    from ..benchmark.robustness import format_robustness, plants_from, plot_robustness, run_robustness
    from ..presets import load_params

    if not a.policy:
        raise InputError("benchmark robustness needs --policy (a policy .zip or an exported folder)")
    if a.plot:
        check_target(a.plot, "--plot")
    plants = plants_from(load_params(a.plant), o.split_list(a.plants, ","), o.split_list(a.effects, ";"))
    policies = o.split_list(a.policy, ",")
    result = run_robustness(policies if len(policies) > 1 else policies[0], plant=a.plant, plants=plants,
                            seeds=a.seeds, duration_s=a.duration, progress=not a.quiet)
    each = result.get("results", [result])
    print("\n\n".join(format_robustness(r) for r in each))
    if a.plot:
        plot_robustness(each[0], a.plot)
    return result


def controllers(a: argparse.Namespace) -> dict:
    from ..benchmark.controllers import format_front, run_controller_benchmark

    if a.plot:
        check_target(a.plot, "--plot")
    result = run_controller_benchmark(policy=a.policy, plant=a.plant, seeds=a.seeds, duration_s=a.duration,
                                      plot=a.plot, progress=not a.quiet, limit=a.limit)
    print(format_front(result))
    return result


def speed(a: argparse.Namespace) -> dict:
    from ..benchmark.speed import format_speed, run_speed

    result = run_speed(quick=a.quick)
    print(format_speed(result))
    return result


def accuracy(a: argparse.Namespace) -> dict:
    from ..benchmark.accuracy import format_accuracy, run_accuracy

    result = run_accuracy(duration_s=a.duration or ACCURACY_DURATION_S, progress=not a.quiet)
    print(format_accuracy(result))
    return result


BENCHMARKS = {"paper": paper, "controllers": controllers, "robustness": robustness, "speed": speed,
              "accuracy": accuracy}


def run(a: argparse.Namespace) -> int:
    check_target(a.json, "--json")
    result = BENCHMARKS[a.which](a)
    if a.json:
        write_json(a.json, result)
    return 0

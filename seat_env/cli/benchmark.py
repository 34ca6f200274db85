"""``seat-env benchmark``: the paper's tables, the controller front, robustness on
other plants, the speed and integration-accuracy benchmarks, and the trainers'
speed."""

from __future__ import annotations

import argparse

from ..atomic import check_target, write_json
from ..errors import InputError
from . import options as o

HINT = "shorten --duration or give fewer --seeds"
WHICH = ("paper", "controllers", "robustness", "speed", "accuracy", "training", "diagnosis")
#: Seconds per run of ``benchmark accuracy`` when --duration is not given.
ACCURACY_DURATION_S = 30.0
#: The options each benchmark reads (``--json`` and ``--quiet`` go with every one); any other given is refused.
TAKES = {"paper": ("plant", "passive", "seeds", "duration"),
         "controllers": ("plant", "seeds", "duration", "policy", "plot", "limit"),
         "robustness": ("plant", "seeds", "duration", "policy", "plot", "plants", "effects"),
         "speed": ("quick",),
         "accuracy": ("duration",),
         "training": ("trainers", "total_timesteps", "eval_every", "seed", "full_budget"),
         "diagnosis": ("cases", "seed", "duration", "address", "workers")}
#: The options' values when not given (None and False otherwise).
DEFAULTS = {"plant": "paper", "passive": "passive", "limit": "cached"}
#: Why a benchmark has no such option, where it is not plain.
WHY_NOT = {"training": "it trains on the config's plant and scores on the validation seeds 32001-32002 of the "
                       "paper plant"}


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "benchmark", help="paper tables, the controller front, robustness, speed, accuracy, training and diagnosis",
        description="paper: the model against Tables 2 and 3. controllers: the TFE-stroke fronts of every "
                    "causal controller family, their envelope, the clairvoyant limit and a policy's margins with "
                    "95 % intervals. robustness: a policy's margin over the envelope recomputed on other plants. "
                    "speed: figures measured in this process against references "
                    "measured in the same run. accuracy: the internal step's TFE and s_tx errors over the "
                    "operating envelope against a 20 kHz reference. training: the PPO trainers side by side "
                    "(env-steps/s, collect/update split, time to a policy that beats the front on the "
                    "validation seeds). diagnosis: detection rates of seat-env diagnose on random cases (effects, "
                    "calibration errors, sensor faults, compounds, none).")
    p.add_argument("which", choices=WHICH)
    o.add_json(p)
    o.add_plant(p, help=None, effects=False)
    p.add_argument("--passive", default="passive", help="passive preset for table3-passive")
    o.add_seeds(p, "excitation seeds, e.g. 101-105 (default: paper 101-105; controllers and robustness "
                   "31001-31008)")
    o.add_duration(p, "seconds per run (default 120; accuracy: 30; diagnosis: 30)")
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
    p.add_argument("--trainers", metavar="A,B", help="(training) rows to run: sb3, sb3-1t, batched, sb3-fast, fast, wide, "
                                                     "jax, jax-ppo (default sb3,batched,fast and jax where JAX is installed)")
    p.add_argument("--total-timesteps", type=o.whole(1), help="(training) budget per trainer (default 3000000)")
    p.add_argument("--eval-every", type=o.whole(1), help="(training) steps between validation scores "
                                                         "(default 100000)")
    p.add_argument("--seed", type=o.seed, help="(training) training seed (default 1); (diagnosis) seed of the "
                                               "draws (default 0)")
    p.add_argument("--full-budget", action="store_true", help="(training) train the whole budget instead of "
                                                               "stopping at the first policy that beats the front")
    p.add_argument("--cases", type=int, metavar="N", help="(diagnosis) cases drawn (default 100)")
    p.add_argument("--address", help="(diagnosis) a Ray cluster to run the cases on (auto, HOST:PORT, "
                   "ray://HOST:10001); default: the local worker pool")
    p.add_argument("--workers", type=int, metavar="N", help="(diagnosis) local processes (default: up to 2)")
    o.add_quiet(p, "(controllers, robustness, accuracy, training, diagnosis) no progress output")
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


def training(a: argparse.Namespace) -> dict:
    from ..benchmark.training import default_trainers, format_training, run_training_benchmark

    result = run_training_benchmark(o.split_list(a.trainers, ",") or default_trainers(),
                                    a.total_timesteps or 3_000_000, a.eval_every or 100_000,
                                    a.seed if a.seed is not None else 1, stop_at_front=not a.full_budget,
                                    progress=not a.quiet)
    print(format_training(result))
    return result


def diagnosis(a: argparse.Namespace) -> dict:
    from ..diagnosis.benchmark import DURATION_S, MIN_DURATION_S, format_benchmark, run_benchmark

    cases = 100 if a.cases is None else a.cases
    if cases < 1:
        raise InputError(f"--cases must be at least 1, got {cases}")
    if a.workers is not None and a.workers < 1:
        raise InputError(f"--workers must be at least 1, got {a.workers}")
    duration = a.duration or DURATION_S
    if duration < MIN_DURATION_S:
        raise InputError(f"--duration {duration:g}: the diagnosis needs runs of at least {MIN_DURATION_S:g} s")
    o.check_samples(6 * duration * 1000.0 * 2, f"benchmark diagnosis: 6 runs of {duration:g} s per case, "
                    "two cases at once", "shorten --duration")
    result = run_benchmark(cases, 0 if a.seed is None else a.seed, duration, address=a.address,
                           workers=a.workers, progress=not a.quiet)
    print(format_benchmark(result))
    return result


BENCHMARKS = {"paper": paper, "controllers": controllers, "robustness": robustness, "speed": speed,
              "accuracy": accuracy, "training": training, "diagnosis": diagnosis}


def check_options(a: argparse.Namespace) -> None:
    """Refuse, in one line, an option that ``a.which`` does not read (it would be ignored)."""
    everything = {dest for takes in TAKES.values() for dest in takes}
    def given_option(dest: str) -> bool:
        value = getattr(a, dest, None)
        return value is not None and value is not False and value != DEFAULTS.get(dest)

    given = [f"--{dest.replace('_', '-')}" for dest in sorted(everything - set(TAKES[a.which])) if given_option(dest)]
    if given:
        why = WHY_NOT.get(a.which) or "its options: " + ", ".join(f"--{d.replace('_', '-')}" for d in TAKES[a.which])
        raise InputError(f"benchmark {a.which} takes no {', '.join(given)} ({why})")


def run(a: argparse.Namespace) -> int:
    check_options(a)
    check_target(a.json, "--json")
    result = BENCHMARKS[a.which](a)
    if a.json:
        write_json(a.json, result)
    return 0

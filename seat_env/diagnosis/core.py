"""``run_diagnosis``: where the model and the stand disagree, what explains the
whole gap (missing effects, wrong nominal values, or both), how much, on runs
the fit never saw, and the corrected plant as a file.

Spec ``diagnosis.md``. One pipeline for both kinds of input:

1. **read**: a folder of measured runs (:mod:`.runs_study`) or a table of
   criteria (:mod:`.summary`), and their held-out part;
2. **locate** the nominal model's gap (:mod:`.where`);
3. **search** (:mod:`.search`): every single candidate (:mod:`.candidates`:
   effects and calibration keys), then compound models refitted together;
4. **verdict** (:mod:`.verdict`, words in :mod:`.words`);
5. **outputs**: ``--json`` (schema ``seat-env/diagnosis/2``), ``--report``
   (:mod:`.report`), ``--export-plant`` and ``--export-sensors``
   (:mod:`.export`), written only after everything succeeded.

For measured runs the measurement chain comes first (:mod:`.sensors`): fitted
from the kinematic identity alone (or read from ``--sensors``), judged on the
held-out runs, and the plant is compared through it.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any, Sequence

from ..atomic import check_apart, check_target
from ..errors import InputError
from ..params import PlantParams
from ..presets import load_params
from ..plant.effects import EFFECTS
from . import fit as fitmod
from .candidates import CALIBRATION_KEYS, single_candidates
from .search import MAX_COMPONENTS
from .words import headline

SCHEMA = "seat-env/diagnosis/2"
TABLE_SUFFIXES = (".csv", ".yaml", ".yml")


def source_kind(path, what: str = "RUNS_DIR") -> str:
    """``runs`` for a folder, ``table`` for a CSV/YAML table file."""
    p = Path(path)
    if p.is_dir():
        return "runs"
    if p.is_file():
        if p.suffix.lower() in TABLE_SUFFIXES:
            return "table"
        raise InputError(f"{path}: {what} must be a folder of runs or a table (.csv, .yaml)")
    raise InputError(f"{path}: no such folder or table file ({what})")


def _names(given: Sequence[str] | None, known, what: str) -> list[str] | None:
    if given is None:
        return None
    names = list(given)
    for n in names:
        if n not in known:
            raise InputError(f"unknown {what} {n!r} (known: {', '.join(known)})")
    return names


def check_inputs(runs_dir_or_table, holdout, json_out, report_dir, export_plant, sensors, export_sensors,
                 self_holdout: str, max_components: int, plant=None) -> str:
    """Refuse bad arguments of :func:`run_diagnosis` before any work; the input's kind
    (``"runs"`` or ``"table"``)."""
    check_target(json_out, "--json")
    check_target(report_dir, "--report", folder=True)
    check_target(export_plant, "--export-plant")
    check_target(export_sensors, "--export-sensors")
    kind = source_kind(runs_dir_or_table)
    if kind == "table" and (sensors is not None or export_sensors is not None):
        raise InputError(f"{runs_dir_or_table}: --sensors and --export-sensors need measured runs (a table of "
                         "criteria holds no channels)")
    if sensors is not None:
        from ..sensor_chain import read_sensors

        read_sensors(sensors)                   # refused now, before any work
    if holdout is not None:
        hk = source_kind(holdout, "--holdout")
        if hk != kind:
            raise InputError(f"{holdout}: --holdout must be a {'folder of runs' if kind == 'runs' else 'table'} "
                             f"like RUNS_DIR")
        if Path(holdout).resolve() == Path(runs_dir_or_table).resolve():
            raise InputError(f"{holdout}: --holdout is RUNS_DIR itself; held-out runs must not be fitted")
    if self_holdout not in ("split", "loro"):
        raise InputError(f"self_holdout must be 'split' or 'loro', got {self_holdout!r}")
    if not (isinstance(max_components, int) and 1 <= max_components <= MAX_COMPONENTS):
        raise InputError(f"max_components must be 1 to {MAX_COMPONENTS}, got {max_components!r}")
    check_apart({"--json": json_out, "--report": report_dir, "--export-plant": export_plant,
                 "--export-sensors": export_sensors},
                [runs_dir_or_table, holdout, sensors, plant if isinstance(plant, (str, Path)) else None])
    return kind


def run_diagnosis(runs_dir_or_table, plant: str | PlantParams = "paper", holdout=None, json_out=None,
                  report_dir=None, progress: bool = True, *, workers: int | None = None,
                  budget: fitmod.Budget | None = None, self_holdout: str = "split",
                  effects: Sequence[str] | None = None, calibrations: Sequence[str] | None = None,
                  export_plant=None, max_components: int = MAX_COMPONENTS, sensors=None,
                  export_sensors=None) -> dict[str, Any]:
    """Diagnose the gap between the model ``plant`` and measured runs (a folder)
    or summary-level criteria (a CSV/YAML table). ``effects`` and
    ``calibrations`` limit the candidates (default: all; ``[]`` for none of a
    kind); ``max_components`` caps the compound model (1: single candidates
    only). Returns the JSON document (schema ``seat-env/diagnosis/2``);
    writes it to ``json_out``, a report to ``report_dir`` and the corrected
    plant to ``export_plant`` when given, only after everything succeeded. ``sensors``: a
    sensors file the model is compared through (no chain is fitted then); ``export_sensors``:
    where to write the measurement chain the diagnosis fitted (measured runs only)."""
    t_start = time.perf_counter()
    kind = check_inputs(runs_dir_or_table, holdout, json_out, report_dir, export_plant, sensors, export_sensors,
                        self_holdout, max_components, plant)
    nominal = plant if isinstance(plant, PlantParams) else load_params(plant)
    singles = single_candidates(nominal, _names(effects, list(EFFECTS), "effect"),
                                _names(calibrations, list(CALIBRATION_KEYS), "calibration key"))
    if kind == "table":
        from . import summary

        doc, plots, found = summary.diagnose(runs_dir_or_table, nominal, holdout, singles, progress, workers,
                                             budget, max_components)
        inp = {"kind": "table", "table": str(runs_dir_or_table), "rows": len(doc["fit_runs"]),
               "holdout_rows": len(doc["holdout"])}
    else:
        from . import runs_study

        doc, plots, found = runs_study.diagnose(runs_dir_or_table, nominal, holdout, singles, progress, workers,
                                                budget or fitmod.STANDARD, self_holdout, max_components, sensors)
        inp = {"kind": "runs", "runs_dir": str(runs_dir_or_table), "runs": len(doc["gap"]["runs"]),
               "holdout_runs": len(doc["holdout"])}
    inp.update({"holdout": None if holdout is None else str(holdout),
                "plant": plant if isinstance(plant, str) else "<PlantParams>",
                "sensors": None if sensors is None else str(sensors)})
    result = {"schema": SCHEMA, **doc, "input": inp}
    if export_plant is not None:
        result["verdict"]["plant_file"] = str(export_plant)
    if export_sensors is not None:
        result["verdict"]["sensors_file"] = str(export_sensors)
    result["line"] = headline(result)
    result["timing"]["total_s"] = round(time.perf_counter() - t_start, 2)
    write_outputs(result, plots, json_out, report_dir, export_plant, found, export_sensors)
    return result


def write_outputs(result: dict, plots: dict, json_out, report_dir, export_plant=None, found=None,
                  export_sensors=None) -> None:
    if export_plant is not None:
        from . import export

        export.write_plant(export_plant, result, found)
    if export_sensors is not None:
        from . import export

        export.write_sensors(export_sensors, result, found)
    if report_dir is not None:
        from . import report

        report.write_report(result, plots, report_dir)
    if json_out is not None:
        from ..atomic import write_json

        write_json(json_out, result)

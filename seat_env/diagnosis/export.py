"""``--export-plant``: the corrected model as a plant file every command accepts.

The file is the spec's flat YAML (``plant-model.md``: every nominal key, SI)
with the accepted calibration values in place of the nominal ones and the
accepted effects' fields; each fitted value carries its ±1 sd as a comment,
and a header names the runs (or rows) it came from, the verdict and its
held-out figures. :func:`seat_env.presets.load_params` reads it back bit for
bit (floats are written with ``repr``).
"""

from __future__ import annotations

import math
from pathlib import Path

from ..atomic import write_text
from ..params import NOMINAL_KEYS, PlantParams
from ..presets import yaml_float


def plant_text(params: PlantParams, result: dict, sd: dict[str, float | None], fitted: dict[str, str]) -> str:
    v = result["verdict"]
    inp = result["input"]
    source = inp.get("runs_dir") or inp.get("table")
    lines = ["# seat-env plant file written by `seat-env diagnose --export-plant`",
             f"# nominal plant: {inp['plant']}; data: {source}; held out: {result['holdout_method']}",
             f"# fit {'rows' if inp['kind'] == 'table' else 'runs'}: {', '.join(result['fit_runs'])}",
             f"# held-out: {', '.join(result['holdout_runs'])}",
             f"# verdict: {result['line']}",
             f"# held-out gap {v['gap_before_db']} -> {v['gap_after_db']} dB (noise floor {v['noise_floor_db']} dB); "
             f"shrink {v['shrink']}, TFE {v['shrink_tfe']}, s_tx {v['shrink_s_tx']}",
             "# fitted values carry their +-1 sd (least-squares Jacobian) and the component they belong to"]
    default = PlantParams()
    data = params.to_dict()
    keys = list(NOMINAL_KEYS) + [k for k in data if k not in NOMINAL_KEYS
                                 and (data[k] != getattr(default, k) or k in fitted)]
    for key in keys:
        line = f"{key}: {yaml_float(data[key])}"
        if key in fitted:
            s = sd.get(key)
            line += f"  # {fitted[key]}, +-{s:.3g}" if s is not None and math.isfinite(s) else f"  # {fitted[key]}"
        lines.append(line)
    return "\n".join(lines) + "\n"


def write_plant(path, result: dict, found) -> Path:
    """Write the corrected plant of a diagnosis (``found`` = (search result, study,
    final plant)); with no accepted component the nominal plant is written, saying so."""
    res, final = found[0], found[2]
    best = res.best
    sd: dict[str, float | None] = {}
    fitted: dict[str, str] = {}
    if best is not None:
        sd = dict(best.final["sd"])
        for c in best.model:
            for k in c.keys:
                fitted[k] = f"{c.kind} {c.label}"
    cmd = [c for c in result["verdict"]["components"] if c.get("form") == "command"]
    if cmd:                                  # a delay before the recorded command adds to any after it
        final = final.replace(delay_s=final.delay_s + cmd[0]["params"]["delay_s"])
        fitted["delay_s"] = "effect control_delay" + ("" if "delay_s" in fitted else "/command")
    text = plant_text(final, result, sd, fitted)
    if best is None:
        text = text.replace("# fitted values carry", "# no component was accepted: this is the nominal plant;\n"
                                                      "# fitted values carry", 1)
    write_text(path, text)
    return Path(path)


def write_sensors(path, result: dict, found) -> Path:
    """``--export-sensors``: the fitted measurement chain (spec ``diagnosis.md``), one mapping
    per channel, each fitted value with its 90 % interval as a comment; with no accepted
    sensor component the ideal chain, saying so. Never a plant key."""
    from ..sensor_chain import IDEAL, write_sensors as write

    stage = found[3] if len(found) > 3 else None
    chain = stage.reported if stage is not None else IDEAL
    inp = result["input"]
    comps = [c for c in result["verdict"]["components"] if c["kind"] == "sensor"]
    notes = {c["name"]: {k: f"90 % interval {lo:.4g} to {hi:.4g}" for k, (lo, hi) in c.get("params_interval", {}).items()
                         if lo is not None and hi is not None} for c in comps}
    header = ["sensors file (the measurement chain) written by `seat-env diagnose --export-sensors`",
              f"data: {inp.get('runs_dir')}; held out: {result['holdout_method']}",
              f"verdict: {result['line']}"]
    if stage is not None and stage.source == "file":
        header.append(f"the chain given with --sensors ({stage.doc.get('file')}), not fitted")
    elif not comps:
        header.append("no measurement-chain fault was found beyond noise: every channel is ideal")
    else:
        header += [f"{c['name']}: {c['advice']}" for c in comps]
    header.append("each channel: recorded = gain * LP(HP(true(t - skew_s))) + offset + drift_per_s * t")
    return write(path, chain, "\n".join(header), notes)

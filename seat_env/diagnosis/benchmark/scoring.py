"""A case's answer against its truth: causes named, parameter errors, interval coverage."""

from __future__ import annotations


def cause(c: dict) -> tuple[str, str]:
    return (c["kind"], c["name"])


def score(parts: list, comps: list, explained: str, kind: str) -> dict:
    """Whether the answer names the truth, and each named part's parameter errors and whether
    its 90 % intervals hold the truth."""
    truth = {cause(p) for p in parts}
    answer = {cause(c) for c in comps}
    named = truth <= answer
    out = {"truth_causes": sorted(map(":".join, truth)), "answer_causes": sorted(map(":".join, answer)),
           "primary": ":".join(cause(comps[0])) if comps else "none",
           "exact": answer == truth, "all_parts": named,
           "complete_wrong": bool(explained == "complete" and (answer - truth or not named)),
           "errors": [], "covered": []}
    for p in parts:
        c = next((c for c in comps if cause(c) == cause(p)), None)
        if c is None:
            continue
        for key, true, fitted, iv in _compared(p, c):
            out["errors"].append({"part": ":".join(cause(p)), "key": key,
                                  "rel_error": abs(fitted - true) / max(abs(true), 1e-12)})
            if iv is not None and None not in iv:
                out["covered"].append({"part": ":".join(cause(p)), "key": key, "inside": bool(iv[0] <= true <= iv[1])})
    return out


def _compared(part: dict, comp: dict) -> list:
    """``(key, truth, fitted, interval)`` of the parameters a part and its answer share (a
    low-pass and a skew compare by their delay in the band; another form, not at all)."""
    from ..words import group_delay_ms

    tp, fp, iv = part["params"], comp.get("params") or {}, comp.get("params_interval") or {}
    if part["kind"] == "sensor":
        def delay(ps):
            if "skew_s" in ps:
                return 1e3 * ps["skew_s"]
            if "lowpass_hz" in ps:
                return group_delay_ms(ps["lowpass_hz"], int(ps.get("lowpass_order", 1)))
            return None
        if ("skew_s" in tp or "lowpass_hz" in tp) and delay(fp) is not None and set(tp) != set(fp) - {"lowpass_order"}:
            return [("delay_ms", delay(tp), delay(fp), None)]
    keys = [k for k in tp if k != "lowpass_order"]
    if not keys or not all(k in fp for k in keys):
        return []
    return [(k, float(tp[k]), float(fp[k]), iv.get(k)) for k in keys]

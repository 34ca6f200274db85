"""``seat-env export-policy``: a policy as ONNX plus its contract, for a stand controller."""

from __future__ import annotations

import argparse


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser("export-policy", help="export a policy to ONNX for a stand controller",
                              description="Write DIR/policy.onnx (raw observation -> volts, deterministic actor) "
                                          "and DIR/policy.json (the contract); run it with "
                                          "seat_env.deploy.OnnxPolicy.")
    p.add_argument("policy", metavar="P.zip", help="a policy trained by seat-env train")
    p.add_argument("--out", required=True, metavar="DIR")
    p.add_argument("--overwrite", action="store_true", help="replace an export already in DIR")
    p.set_defaults(func=run)
    return p


def run(a: argparse.Namespace) -> int:
    from ..agents.export import export_policy
    from ..deploy import OnnxPolicy

    info = export_policy(a.policy, a.out, overwrite=a.overwrite)
    us = OnnxPolicy(a.out).latency_us()
    print(f"{a.out}/policy.onnx + policy.json: {info['input']['shape'][1]} inputs (frame stack "
          f"{info['input']['frame_stack']}) -> volts in [{info['output']['range'][0]:g}, {info['output']['range'][1]:g}] "
          f"at {info['control_hz']:g} Hz; max |ONNX - SB3| {info['check']['max_abs_error_v']:.1e} V over "
          f"{info['check']['observations']} observations; sha256 {info['sha256'][:16]}...")
    print(f"latency per action (OnnxPolicy.act, one thread, median of 20000): {us:.1f} us")
    return 0

"""Which Ray a run uses: its own local Ray, or a cluster at an address; and the line that says so.

``connect(None, num_cpus)`` starts a Ray for this run only, ``ray.init(address="local")``:
whatever runs on the machine is not looked at, neither a Ray head started with
``ray start``, nor the ``ray_current_cluster`` file a crashed head leaves behind,
nor ``RAY_ADDRESS`` (Ray: an explicit address overrides ``RAY_ADDRESS``, and
``"local"`` starts a new instance even where one runs already).

``connect("auto" | "HOST:PORT" | "ray://HOST:PORT", None)`` joins that cluster and
brings no resources of its own. ``auto`` is resolved as Ray resolves it:
``RAY_ADDRESS``, else the address the latest ``ray start`` on this machine wrote
to ``ray_current_cluster`` in Ray's temp dir (``$RAY_TMPDIR/ray``, else
``$TMPDIR/ray``, else ``/tmp/ray``), else any Ray running here. An address that
cannot be reached is an :class:`~seat_env.errors.InputError` naming the address
and where it came from (the option, ``RAY_ADDRESS`` or that file), found by a
TCP connection first, so that a dead address fails at once instead of through Ray's retries.

``ray.shutdown()`` ends the connection (and the local Ray). Importing this module
does not import Ray.
"""

from __future__ import annotations

import contextlib
import os
import socket
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

from ..errors import InputError

MISSING_RAY = 'this command needs Ray: pip install -c constraints.txt "seat-env[sweep]"'
#: Seconds to wait for a TCP connection to the cluster's address before calling it unreachable.
PROBE_TIMEOUT_S = 5.0
#: ray.init options of every connection: no dashboard, workers' output and Ray's info logs kept
#: out of the command's output.
INIT_OPTIONS = dict(include_dashboard=False, log_to_driver=False, logging_level="ERROR")


@dataclass(frozen=True)
class ClusterInfo:
    """The Ray a run uses. ``address``: the cluster joined (None: a local Ray started
    for this run); ``source``: where that address came from; ``cpus``: the CPUs Ray
    reports for the whole cluster."""

    address: str | None
    source: str
    cpus: float
    ignored: str = ""  # RAY_ADDRESS's value when a local Ray was started anyway

    @property
    def local(self) -> bool:
        return self.address is None

    def line(self) -> str:
        """One line for a command's output: which Ray, and the CPUs it sees."""
        cpus = f"{self.cpus:g} CPU{'s' if self.cpus != 1 else ''}"
        if self.local:
            note = f"; RAY_ADDRESS={self.ignored} not used (--address auto joins it)" if self.ignored else ""
            return f"Ray: local, started for this run, {cpus}{note}"
        return f"Ray: cluster at {self.address} (from {self.source}), {cpus}"


def ray_address_file() -> Path:
    """Where ``ray start`` records the latest cluster on this machine (Ray's default temp dir)."""
    root = os.environ.get("RAY_TMPDIR") or (os.environ.get("TMPDIR") if sys.platform.startswith("linux") else None)
    return Path(root or "/tmp") / "ray" / "ray_current_cluster"


def resolve_address(address: str, option: str = "--address") -> tuple[str, str]:
    """``(address to join, where it came from)`` for a user's ``address``; ``"auto"``
    stays ``"auto"`` only when neither RAY_ADDRESS nor Ray's address file names one
    (Ray then looks for a Ray running on this machine)."""
    if address != "auto":
        return address, option
    env = os.environ.get("RAY_ADDRESS", "").strip()
    if env:
        return env, f"RAY_ADDRESS, read by {option} auto"
    f = ray_address_file()
    try:
        recorded = f.read_text().strip() if f.is_file() else ""
    except OSError:
        recorded = ""
    if recorded:
        return recorded, f"{f}, read by {option} auto"
    return "auto", f"{option} auto"


def check_reachable(address: str, source: str) -> None:
    """Raise InputError unless a TCP connection to ``address`` (HOST:PORT, optionally
    ``ray://``) opens within :data:`PROBE_TIMEOUT_S`."""
    hostport = address.split("://", 1)[-1]
    host, _, port = hostport.rpartition(":")
    if not host or not port.isdigit():
        raise InputError(f"Ray address {address!r} (from {source}) is not HOST:PORT, ray://HOST:PORT or auto")
    try:
        socket.create_connection((host.strip("[]"), int(port)), timeout=PROBE_TIMEOUT_S).close()
    except OSError as exc:
        why = exc.strerror or str(exc) or type(exc).__name__
        raise InputError(f"cannot reach a Ray cluster at {address} (from {source}): {why.lower()}") from None


def connect(address: str | None, num_cpus: int | None = None, *, option: str = "--address",
            temp_dir: str | None = None) -> ClusterInfo:
    """Start a local Ray for this run (``address`` None; ``num_cpus`` None: all the
    machine's) or join the cluster at ``address``. ``option`` names the command-line
    option ``address`` came from, for messages; ``temp_dir`` (absolute): the local
    Ray's root folder instead of Ray's default."""
    if address and num_cpus is not None:
        raise InputError(f"--num-cpus applies to a local Ray only (a cluster at {option} brings its own)")
    try:
        import ray
    except ImportError:
        raise InputError(MISSING_RAY) from None
    if not address:
        ray.init(address="local", num_cpus=num_cpus, _temp_dir=temp_dir, **INIT_OPTIONS)
        return ClusterInfo(None, "", _cpus(ray), os.environ.get("RAY_ADDRESS", "").strip())
    target, source = resolve_address(address, option)
    if target != "auto":
        check_reachable(target, source)
    try:
        with _held_stderr():
            ray.init(address=target, **INIT_OPTIONS)
    except (ConnectionError, RuntimeError, ValueError) as exc:
        if target == "auto":
            raise InputError(f"no running Ray found for {option} auto (RAY_ADDRESS is unset and "
                             f"{ray_address_file()} names no cluster); start one with ray start --head, "
                             f"or leave out {option} for a local Ray") from None
        why = "it accepts connections, but no Ray answers" if str(exc).startswith("Failed to connect") else exc
        raise InputError(f"cannot join a Ray cluster at {target} (from {source}): {why}") from None
    if target == "auto":
        target = ray.get_runtime_context().gcs_address
    return ClusterInfo(target, source, _cpus(ray))


@contextlib.contextmanager
def _held_stderr():
    """Hold back what is written to file descriptor 2 (Ray's core logs each failed attempt
    to reach a GCS there, once a second) and pass it on only if the block succeeds: a
    failed join is one line."""
    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError):  # no descriptor 2 to hold
        yield
        return
    with tempfile.TemporaryFile() as held:
        os.dup2(held.fileno(), 2)
        ok = False
        try:
            yield
            ok = True
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            if ok:
                held.seek(0)
                os.write(2, held.read())


def _cpus(ray) -> float:
    return float(ray.cluster_resources().get("CPU", 0.0))

"""The suite's guard against numba caches older than the kernels they were compiled from."""

from conftest import drop_stale_kernel_caches


def test_a_changed_kernel_source_drops_every_cached_kernel(tmp_path):
    package = tmp_path / "pkg"
    (package / "sub" / "__pycache__").mkdir(parents=True)
    kernel = package / "sub" / "kernel.py"
    kernel.write_text("from numba import njit\n\n@njit(cache=True)\ndef f(x):\n    return x\n")
    (package / "plain.py").write_text("X = 1\n")
    cached = [package / "sub" / "__pycache__" / "kernel.f-3.py311.nbi",
              package / "sub" / "__pycache__" / "kernel.f-3.py311.0.nbc"]

    def compile_all():
        for c in cached:
            c.write_bytes(b"cached")

    compile_all()
    assert drop_stale_kernel_caches(package)                   # no digest yet: nothing to trust
    assert not any(c.exists() for c in cached)
    compile_all()
    assert not drop_stale_kernel_caches(package)               # unchanged sources keep the caches
    assert all(c.exists() for c in cached)
    (package / "plain.py").write_text("X = 2\n")               # not a kernel source
    assert not drop_stale_kernel_caches(package) and all(c.exists() for c in cached)
    kernel.write_text(kernel.read_text().replace("return x", "return x + 1"))
    assert drop_stale_kernel_caches(package)
    assert not any(c.exists() for c in cached)

"""Make ``gymnasium.make("SeatSuspension-v0")`` work without importing seat_env.

Gymnasium 1.x has no plugin entry points, so the installed ``.pth`` file imports
this module at interpreter start. It costs nothing until Gymnasium itself is
imported: a one-shot import hook then registers seat-env's environments (string
entry points only, so numba is not loaded until an env is made).
"""

import importlib.util
import sys


def _register():
    try:
        from seat_env.registration import register_envs

        register_envs()
    except Exception:  # never break an interpreter start over an optional hook
        pass


class _AfterGymnasium:
    def find_spec(self, name, path=None, target=None):
        if name != "gymnasium":
            return None
        sys.meta_path.remove(self)
        spec = importlib.util.find_spec(name)
        if spec is None or spec.loader is None or not hasattr(spec.loader, "exec_module"):
            return spec
        exec_module = spec.loader.exec_module

        def exec_then_register(module):
            exec_module(module)
            _register()

        spec.loader.exec_module = exec_then_register
        return spec


def install():
    if "gymnasium" in sys.modules:
        _register()
    elif not any(isinstance(f, _AfterGymnasium) for f in sys.meta_path):
        sys.meta_path.insert(0, _AfterGymnasium())


try:
    install()
except Exception:
    pass

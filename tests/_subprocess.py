"""Fresh interpreters for the start-up tests (the test session itself has every kernel loaded)."""

import os
import subprocess
import sys

import poise


def env(**extra) -> dict:
    """This environment with this checkout's poise first on the path, updated by ``extra``."""
    e = dict(os.environ)
    e.update(extra)
    e["PYTHONPATH"] = os.pathsep.join([os.path.dirname(os.path.dirname(poise.__file__)), e.get("PYTHONPATH", "")])
    return e


def run_py(code: str, tmp_path, **extra) -> str:
    """The standard output of ``python -c code`` with its own marker directory under ``tmp_path``."""
    e = env(**{"POISE_CACHE_DIR": str(tmp_path / "cache"), **extra})
    return subprocess.run([sys.executable, "-c", code], env=e, capture_output=True, text=True, check=True).stdout


def run_module(module: str, *args) -> None:
    """``python -m module args`` (raises if it fails)."""
    subprocess.run([sys.executable, "-m", module, *map(str, args)], env=env(), check=True)

"""The installed shape: import names under the rosefly namespace, and nothing bare at the top of site-packages."""

import subprocess
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
TOP = ("guidance", "aircraft", "sim")


def test_every_package_folder_is_installed_under_rosefly():
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    listed = set(config["packages"])
    found = {"rosefly." + ".".join(init.parent.relative_to(ROOT).parts)
             for top in TOP for init in (ROOT / top).rglob("__init__.py")}
    assert listed == found
    assert config["package-dir"] == {f"rosefly.{top}": top for top in TOP}


def test_importing_everything_never_loads_a_bare_top_level_name(tmp_path):
    # Run outside the checkout, so that the folders are not importable by their bare names.
    code = ("import sys, pkgutil, importlib, rosefly.guidance, rosefly.aircraft, rosefly.sim\n"
            "for pkg in (rosefly.guidance, rosefly.aircraft, rosefly.sim):\n"
            "    for m in pkgutil.walk_packages(pkg.__path__, pkg.__name__ + '.'):\n"
            "        importlib.import_module(m.name)\n"
            f"print(sorted(n for n in sys.modules if n.split('.')[0] in {TOP!r}))\n")
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"

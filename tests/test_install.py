"""The installed shape: import names under the rosefly namespace, and nothing bare at the top of site-packages."""

import shutil
import subprocess
import sys
import tomllib
import zipfile
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
TOP = ("guidance", "aircraft", "sim")


def _run(command: list[str], cwd: Path) -> str:
    """Standard output of a command that must succeed (its standard error shown when it does not)."""
    done = subprocess.run(command, cwd=cwd, capture_output=True, text=True)
    assert done.returncode == 0, f"{command[:4]} exited {done.returncode}:\n{done.stderr}"
    return done.stdout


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
    assert _run([sys.executable, "-c", code], cwd=tmp_path).strip() == "[]"


def _source_copy(destination: Path) -> Path:
    """The repository's files (tracked and new, not ignored) copied to ``destination``.

    Building from a copy keeps a ``build/`` folder left in the checkout by an earlier build from
    slipping stale modules into the wheel, and leaves the checkout untouched.
    """
    listed = _run(["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"], cwd=ROOT)
    for name in filter(None, listed.split("\0")):
        source = ROOT / name
        if source.is_file():  # a tracked file deleted in the work tree is not part of the build
            (destination / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(source, destination / name)
    return destination


def _build_isolation_flags() -> list[str]:
    """``--no-build-isolation`` when this environment has the build backend pyproject.toml asks for.

    Otherwise pip installs it from the package index into an isolated build environment (a few s).
    """
    requires = tomllib.loads((ROOT / "pyproject.toml").read_text())["build-system"]["requires"]
    try:
        from packaging.requirements import Requirement
        wanted = [Requirement(r) for r in requires]
        ok = all(w.specifier.contains(version(w.name), prereleases=True) for w in wanted)
    except (ImportError, PackageNotFoundError):
        ok = False
    return ["--no-build-isolation"] if ok else []


def test_the_built_wheel_holds_every_module_under_rosefly_and_nothing_else(tmp_path):
    source = _source_copy(tmp_path / "src")
    _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--quiet", *_build_isolation_flags(), str(source),
          "-w", str(tmp_path / "dist")], cwd=tmp_path)
    (wheel,) = (tmp_path / "dist").glob("rosefly-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    tops = {name.split("/")[0] for name in names}
    assert tops == {"rosefly", "-".join(wheel.name.split("-")[:2]) + ".dist-info"}  # rosefly-0.1.0.dist-info
    modules = {name for name in names if name.endswith(".py")}
    expected = {"rosefly/" + path.relative_to(source).as_posix()
                for top in TOP for path in (source / top).rglob("*.py")}
    assert modules == expected
    assert "rosefly/aircraft/holds.xml" in names  # the inner loops, a JSBSim system: package data

"""Every name in every package's ``__all__`` resolves, and him never imports the simulator."""

import importlib
import pkgutil
import subprocess
import sys

import pytest

import him
import sim_assets
import teleop

PACKAGES = sorted(
    {
        name
        for pkg in (him, teleop, sim_assets)
        for name in [pkg.__name__, *(m.name for m in pkgutil.walk_packages(pkg.__path__, pkg.__name__ + "."))]
        if importlib.util.find_spec(name).submodule_search_locations is not None
    }
)


@pytest.mark.parametrize("package", PACKAGES)
def test_all_names_resolve(package):
    mod = importlib.import_module(package)
    names = getattr(mod, "__all__", None)
    assert names is not None, f"{package} has no __all__"
    assert len(names) == len(set(names)), f"{package}.__all__ has duplicates"
    for name in names:
        assert hasattr(mod, name), f"{package}.__all__ lists {name!r}, which does not resolve"


def test_him_does_not_import_the_simulator():
    code = (
        "import sys, him, him.cli, pkgutil, importlib\n"
        "for m in pkgutil.walk_packages(him.__path__, 'him.'):\n"
        "    importlib.import_module(m.name)\n"
        "bad = [m for m in ('mujoco', 'mink', 'gymnasium', 'teleop') if m in sys.modules]\n"
        "print(','.join(bad))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "", f"him imported {out.stdout.strip()}"


def test_import_him_does_not_load_scikit_learn():
    """`import him` (and so the start of the `him` command) stays quick: scikit-learn waits for its use."""
    code = "import sys, him, him.errors, him.cli.app\nprint('sklearn' in sys.modules)\n"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


HEAVY = ("sklearn", "skops", "matplotlib", "h5py", "scipy", "numba", "mujoco", "mink", "cv2")


def test_building_the_parser_loads_no_heavy_library():
    """`him --help`, `him motions` and argument errors answer at once: every verb (the simulator's too)
    registers its options without importing what it runs on."""
    code = (
        "import sys, him.cli.app\n"
        "parser = him.cli.app.build_parser()\n"
        "verbs = parser._subparsers._group_actions[0].choices\n"
        "print(','.join(sorted(verbs)))\n"
        f"print(','.join(m for m in {HEAVY!r} if m in sys.modules))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    verbs, loaded = out.stdout.splitlines()
    assert {"train", "experiment", "import", "stream", "generate", "teleop", "demo", "evaluate-env"} <= set(
        verbs.split(",")
    )
    assert loaded == "", f"building the parser imported {loaded}"


@pytest.mark.parametrize("package", PACKAGES)
def test_lazy_exports_are_listed(package):
    """A package's lazily imported names (its `if TYPE_CHECKING:` imports) are all in its __all__, and
    none is also the name of one of its modules (importing that module would replace the name)."""
    from him._lazy import lazy_names

    mod = importlib.import_module(package)
    if getattr(mod, "__getattr__", None) is None:
        return
    lazy = set(lazy_names(mod.__file__))
    assert lazy <= set(mod.__all__)
    assert not lazy & {m.name for m in pkgutil.iter_modules(mod.__path__)}


def test_not_fitted_yet_error_is_one_class_and_scikit_learns():
    from sklearn.exceptions import NotFittedError

    import him.errors

    cls = him.errors.NotFittedYetError
    assert cls is him.NotFittedYetError and cls is him.errors.NotFittedYetError
    assert issubclass(cls, NotFittedError) and issubclass(cls, him.HimError) and issubclass(cls, RuntimeError)
    assert (cls.__module__, cls.__qualname__) == ("him.errors", "NotFittedYetError")
    with pytest.raises(AttributeError, match="has no attribute 'NoSuchError'"):
        _ = him.errors.NoSuchError

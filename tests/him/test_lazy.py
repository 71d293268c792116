"""Lazy re-exports (him._lazy): names import their module on first use, submodules resolve, and a
package's light module imports without its heavy siblings."""

import subprocess
import sys
import textwrap

import pytest

from him._lazy import lazy_names


def _run(code: str) -> str:
    out = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    return out.stdout.strip()


def test_lazy_names_reads_the_type_checking_imports(tmp_path):
    init = tmp_path / "__init__.py"
    init.write_text(
        "from typing import TYPE_CHECKING\n"
        "from a.eager import E\n"
        "if TYPE_CHECKING:\n"
        "    from pkg.one import A, B as C\n"
        "    from pkg.two import D\n"
    )
    assert lazy_names(init) == {"A": ("pkg.one", "A"), "C": ("pkg.one", "B"), "D": ("pkg.two", "D")}


def test_lazy_names_refuses_other_statements(tmp_path):
    init = tmp_path / "__init__.py"
    init.write_text("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    import pkg.one\n")
    with pytest.raises(SyntaxError, match=r"__init__.py:3: only 'from package.module import name'"):
        lazy_names(init)


def test_a_name_imports_its_module_on_first_use():
    out = _run(
        """
        import sys, him.emg
        before = "him.emg.segmenter" in sys.modules
        cls = him.emg.Segmenter
        print(before, "him.emg.segmenter" in sys.modules, cls.__module__, "Segmenter" in vars(him.emg))
        """
    )
    assert out == "False True him.emg.segmenter True"


def test_submodules_resolve_as_attributes_and_unknown_names_fail():
    out = _run(
        """
        import him.stream
        print(him.stream.replay.__name__)
        try:
            him.stream.no_such_thing
        except AttributeError as err:
            print(err)
        """
    )
    assert out.splitlines() == ["him.stream.replay", "module 'him.stream' has no attribute 'no_such_thing'"]


def test_a_light_module_imports_without_its_heavy_siblings():
    """The sEMG features need numpy only: importing them loads neither scikit-learn nor h5py."""
    out = _run(
        """
        import sys
        import him.emg.features, him.data.recording, him.stream.source, him.recognition.choices
        print(",".join(m for m in ("sklearn", "h5py", "matplotlib") if m in sys.modules))
        """
    )
    assert out == ""


def test_dir_lists_the_lazy_names():
    import him.classify

    assert {"ADAGClassifier", "grid_search", "CLASSIFIER_NAMES"} <= set(dir(him.classify))

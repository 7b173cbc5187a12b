"""The public API of ``hmlv``: names, lazy loading, the callable subpackages, doctests."""

from __future__ import annotations

import doctest
import importlib
import inspect
import subprocess
import sys

import hmlv

EXPECTED = {
    "load_mln": ("hmlv.lang.api", ("path",)),
    "load_db": ("hmlv.lang.api", ("path", "program")),
    "infer": ("hmlv.infer.api", ("mln", "evidence", "queries", "method")),
    "learn": ("hmlv.learn.api", ("mln", "databases", "method")),
    "extract": ("hmlv.vision.api", ("image_or_path", "preset", "relaxed", "roi")),
    "detect": ("hmlv.hierarchy.api", ("image", "model", "options")),
}


def test_all_lists_the_api_and_the_version():
    assert sorted(hmlv.__all__) == sorted([*EXPECTED, "__version__"])
    assert isinstance(hmlv.__version__, str) and hmlv.__version__.count(".") == 2


def test_each_name_is_the_function_of_its_module():
    for name, (module, params) in EXPECTED.items():
        value = getattr(hmlv, name)
        target = getattr(importlib.import_module(module), name)
        assert callable(value)
        if name in ("infer", "learn"):
            # hmlv.infer / hmlv.learn may be bound to the (callable) subpackage
            assert value is target or value.__name__ == f"hmlv.{name}"
        else:
            assert value is target
        signature = inspect.signature(target)
        assert list(signature.parameters)[:len(params)] == list(params)
        assert target.__doc__ and "Parameters" in target.__doc__ or name.startswith("load")


def test_unknown_attribute_is_an_attribute_error():
    try:
        hmlv.infr  # noqa: B018
    except AttributeError as error:
        assert "infr" in str(error)
    else:
        raise AssertionError("hmlv.infr resolved")


_PROBE = r"""
import sys, tempfile, pathlib
{first}
import hmlv
d = pathlib.Path(tempfile.mkdtemp())
(d / "p.mln").write_text("t = {{A, B}}\nP(t)\nQ(t)\n1.0 P(x) => Q(x)\n")
(d / "e.db").write_text("P(A)\n")
r = hmlv.infer(d / "p.mln", [d / "e.db"], queries="Q", method="exact")
(d / "l.mln").write_text("t = {{A, B}}\nP(t)\nQ(t)\nP(x) => Q(x)\n")
(d / "t.db").write_text("P(A)\nQ(A)\n")
w = hmlv.learn(d / "l.mln", [d / "t.db"], method="pll")
print(repr(r.marginal_map()["Q(A)"]), len(w.weights), callable(hmlv.infer), callable(hmlv.learn))
"""


def _probe(first: str) -> str:
    out = subprocess.run([sys.executable, "-c", _PROBE.format(first=first)],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    return out.stdout.split()


def test_infer_and_learn_callable_whatever_was_imported_first():
    # P(Q(A) | P(A)) under 1.0 P(x) => Q(x): e / (1 + e)
    import math

    expected = math.e / (1 + math.e)
    for first in ("", "import hmlv.infer.bp, hmlv.learn.pll",
                  "import hmlv.infer; import hmlv.learn", "from hmlv.infer import result"):
        marginal, n_weights, c1, c2 = _probe(first)
        assert abs(float(marginal) - expected) < 1e-6, first
        assert int(n_weights) >= 1 and c1 == c2 == "True"


def test_module_doctests_pass():
    import hmlv.errors
    import hmlv.ground.network

    for module in (hmlv.errors, hmlv.ground.network):
        failed, attempted = doctest.testmod(module, optionflags=doctest.ELLIPSIS)
        assert attempted > 0 and failed == 0, module.__name__

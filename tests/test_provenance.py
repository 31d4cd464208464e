"""The model code's fingerprint (`provenance.model_code`) reads what the code does: comments, docstrings and
spacing aside, and from the source's text, so that two Python versions (a GPU machine's and this one's) agree."""

from __future__ import annotations

from mjx_khepera._src import provenance


def _code(tmp_path, text: str) -> str:
    path = tmp_path / "module.py"
    path.write_text(text, encoding="utf-8")
    return provenance._code(path)


def test_comments_docstrings_and_spacing_leave_the_fingerprint_as_it_is(tmp_path):
    base = 'def f(x):\n    """Add one."""\n    return x + 1  # one more\n'
    same = '"""A module."""\n\n\ndef f(x):\n    """Add one,\n    said twice."""\n    return x   +   1\n'
    assert _code(tmp_path, base) == _code(tmp_path, same) == "def f(x): return x + 1"


def test_a_change_of_code_changes_it(tmp_path):
    assert _code(tmp_path, "def f(x):\n    return x + 2\n") != _code(tmp_path, "def f(x):\n    return x + 1\n")
    assert _code(tmp_path, 's = "# not a comment"\n') == 's = "# not a comment"'
    assert _code(tmp_path, 'def f(): """inline, kept"""\n') == 'def f(): """inline, kept"""'


def test_the_fingerprint_is_short_and_stable_within_a_process():
    assert provenance.model_code() == provenance.model_code() and len(provenance.model_code()) == 12


def test_the_xla_flags_in_force_are_recorded_as_one_spaced_string(monkeypatch):
    """XLA:GPU's autotuning (and any flag) can change a result's last bits, so a result names the flags it ran
    under."""
    monkeypatch.setenv("XLA_FLAGS", "  --xla_gpu_autotune_level=0   --xla_backend_optimization_level=0 ")
    assert provenance.provenance()["xla_flags"] == "--xla_gpu_autotune_level=0 --xla_backend_optimization_level=0"
    monkeypatch.delenv("XLA_FLAGS")
    assert provenance.provenance()["xla_flags"] == ""

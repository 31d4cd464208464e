"""Fuzzing the config loader: random YAML documents and random `--set` lists give either a config or a one-line
ConfigError, never another exception, each within a second (hypothesis; bounded examples, so the file stays fast).
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mjx_khepera._src.config import DEFAULT, ConfigError, ExperimentConfig, to_dict
from mjx_khepera._src.experiment import load_experiment

SMOKE = Path(__file__).parents[2] / "configs" / "smoke.yaml"
# The second is CPU time (process_time), so that other jobs on the machine do not fail the test.
FUZZ = settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True)


def dotted_keys(data: dict, prefix: str = "") -> list[str]:
    keys = []
    for key, value in data.items():
        keys.append(prefix + key)
        if isinstance(value, dict):
            keys += dotted_keys(value, f"{prefix}{key}.")
    return keys


KEYS = dotted_keys(to_dict(DEFAULT))
NAMES = sorted({k.rsplit(".", 1)[-1] for k in KEYS})
# Values a user might type, and the edges of YAML: numbers at their limits, aliases, tags, flow collections.
TOKENS = [
    "0", "-1", "1", "3", "1.5", ".nan", ".inf", "-.inf", "1e999", "9" * 30, "2147483647", "true", "null", "~", "''",
    "[]", "{}", "[1, 2]", "[TL, CO]", "{a: 1}", "yes", "2026-12-17", "!!binary aGk=", "!!set {a}", "&a [*a]", "*b",
    "[", "]", "{", ":", "- x", "'unterminated", "\"x\"", "pde", "front", "tanh", "random", "S_WALL", "CO", "%",
    "!!python/object:os.system x", "0x10", "0o7", "+1", "1_000", "[[[[]]]]", "{x: [{y: [1]}]}",
]  # fmt: skip
scalars = st.one_of(
    st.none(), st.booleans(), st.integers(), st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=12)
)
documents = st.recursive(
    scalars,
    lambda inner: st.one_of(
        st.lists(inner, max_size=4),
        st.dictionaries(st.one_of(st.sampled_from(NAMES), st.text(max_size=8)), inner, max_size=5),
    ),
    max_leaves=25,
)
sections = st.dictionaries(st.sampled_from(["env", "optimiser", "evaluation", "output", "validity", "sweep", "seed",
                                            "name", "devices", "other"]), documents, max_size=4)  # fmt: skip
values = st.one_of(st.sampled_from(TOKENS), st.text(max_size=16))
overrides = st.lists(
    st.one_of(
        st.builds(lambda k, v: f"{k}={v}", st.sampled_from(KEYS), values),
        st.builds(lambda k, v: f"{k}={v}", st.text(max_size=12), values),
        st.text(max_size=20),
    ),
    max_size=4,
)


def outcome(path: Path | None, sets: list[str]) -> None:
    """load_experiment(path, sets) is a config or a one-line ConfigError, within a second of CPU time."""
    start = time.process_time()
    try:
        assert isinstance(load_experiment(path, sets), ExperimentConfig)
    except ConfigError as error:
        message = str(error)
        assert message and "\n" not in message, message
    assert time.process_time() - start < 1.0


def written(text: str) -> Path:
    handle = tempfile.NamedTemporaryFile("w", suffix=".yaml", delete=False)
    with handle:
        handle.write(text)
    return Path(handle.name)


@FUZZ
@given(sections)
def test_random_documents(data):
    path = written(yaml.safe_dump(data))
    try:
        outcome(path, [])
    finally:
        path.unlink()


@FUZZ
@given(st.text(alphabet=st.sampled_from(list("ab:-[]{},&*!#|>'\"\n .0123456789")), max_size=60))
def test_random_yaml_text(text):
    path = written(text)
    try:
        outcome(path, [])
    finally:
        path.unlink()


@FUZZ
@given(overrides)
def test_random_set_lists(sets):
    outcome(SMOKE, sets)

"""The README's runnable snippets (fenced ``python`` blocks after a ``<!-- readme-snippet: NAME -->``
marker) execute as written, so they cannot rot."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"
_SNIPPET = re.compile(r"<!-- readme-snippet: ([\w-]+) -->\s*\n```python\n(.*?)\n```", re.S)


def snippets() -> dict[str, str]:
    return {name: code for name, code in _SNIPPET.findall(README.read_text(encoding="utf-8"))}


def test_the_readme_has_the_step_api_and_environment_snippets():
    assert {"step-api", "gym-env"} <= set(snippets())


@pytest.mark.parametrize("name", sorted(snippets()))
def test_readme_snippet_runs(name, capsys):
    if name == "gym-env":
        pytest.importorskip("gymnasium")
    exec(compile(snippets()[name], f"README.md:{name}", "exec"), {"__name__": f"readme_{name}"})
    assert capsys.readouterr().out.strip()  # each snippet prints its result

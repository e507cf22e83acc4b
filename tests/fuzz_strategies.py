"""Input mutations for the property-based tests (tests/test_fuzz_inputs.py) and the long fuzzing
benchmark (benchmarks/fuzz_inputs.py).

A case is a mutated copy of a bundled scenario (types, values, keys, YAML structure) or of a
valid robot log (CSV / NPZ) or identified-model file. The invariant checked on every case
(:func:`check_outcome`): exit 0, or exit 2 with ONE bounded message ``impctl: error: ...`` —
never a traceback. Some mutations carry an oracle (``must_refuse``): an unknown key or a
non-finite number must never be accepted.
"""

from __future__ import annotations

import io
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml
from hypothesis import strategies as st

MAX_ERROR_CHARS = 2000  # the bound on an error message (an alias bomb once made one of 358 MB)


@dataclass
class Case:
    """One fuzz input: ``files`` (name → bytes) to write, then ``argv`` (with {dir} expanded)."""

    kind: str
    description: str
    files: dict[str, bytes]
    argv: list[str]
    must_refuse: bool = False
    mutated_key: str | None = None
    extra: dict = field(default_factory=dict)


# ------------------------------------------------------------------ values

SPECIAL_FLOATS = [0.0, -0.0, -1.0, 1e-300, 1e-9, 1e9, 1e308, -1e308, math.inf, -math.inf, math.nan]
SPECIAL_INTS = [0, -1, 1, 2, 7, 10**6, 10**12, 2**63, -(2**63), 10**30]
SPECIAL_STRINGS = ["", "x", "../..", "/etc/passwd", "home", "current", "none", "nominal", "a" * 300, "\t", "1e5"]


def scalar_values():
    return st.one_of(
        st.none(),
        st.booleans(),
        st.sampled_from(SPECIAL_INTS),
        st.integers(min_value=-1000, max_value=1000),
        st.sampled_from(SPECIAL_FLOATS),
        st.floats(allow_nan=True, allow_infinity=True, width=64),
        st.sampled_from(SPECIAL_STRINGS),
        st.text(max_size=12),
    )


def any_values():
    return st.recursive(
        scalar_values(),
        lambda children: st.one_of(
            st.lists(children, max_size=7),
            st.dictionaries(st.sampled_from(["kind", "x", "name", "1", "params"]), children, max_size=3),
        ),
        max_leaves=8,
    )


# ------------------------------------------------------------------ the scenario tree


def paths(node, prefix=()):
    """Every (path, value) in a YAML tree (mapping keys and list indices)."""
    out = [(prefix, node)]
    if isinstance(node, dict):
        for k, v in node.items():
            out.extend(paths(v, (*prefix, k)))
    elif isinstance(node, list) and len(node) <= 20:
        for i, v in enumerate(node):
            out.extend(paths(v, (*prefix, i)))
    return out


def _get(tree, path):
    for p in path:
        tree = tree[p]
    return tree


def _set(tree, path, value):
    parent = _get(tree, path[:-1])
    parent[path[-1]] = value


def _dotted(path) -> str:
    out = ""
    for p in path:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else str(p))
    return out


@st.composite
def tree_mutation(draw, raw: dict):
    """(mutated tree, description, must_refuse, dotted key) — one structural or value change."""
    import copy

    tree = copy.deepcopy(raw)
    all_paths = [p for p, _ in paths(tree) if p]
    path = draw(st.sampled_from(all_paths))
    value = _get(tree, path)
    op = draw(st.sampled_from(["replace", "scale", "delete", "add_key", "rename", "nonfinite", "resize", "nest"]))
    must_refuse = False
    if op == "replace":
        new = draw(any_values())
        _set(tree, path, new)
        desc = f"{_dotted(path)} = {new!r:.60}"
    elif op == "scale" and isinstance(value, (int, float)) and not isinstance(value, bool):
        k = draw(st.sampled_from([-12, -6, -3, -1, 1, 3, 6, 12, 300]))
        sign = draw(st.sampled_from([1, -1]))
        with np.errstate(over="ignore"):
            new = sign * float(value) * (10.0**k if k < 300 else 1e300)
        _set(tree, path, new)
        desc = f"{_dotted(path)} = {value!r} × {sign}e{k}"
    elif op == "delete" and not isinstance(path[-1], int):
        del _get(tree, path[:-1])[path[-1]]
        desc = f"del {_dotted(path)}"
    elif op == "add_key" and isinstance(value, dict):
        value["zz_unknown_key"] = draw(scalar_values())
        desc = f"{_dotted(path)}.zz_unknown_key added"
        must_refuse = True
    elif op == "rename" and not isinstance(path[-1], int) and len(str(path[-1])) > 2:
        parent = _get(tree, path[:-1])
        key = str(path[-1])
        cut = draw(st.integers(0, len(key) - 1))
        parent[key[:cut] + key[cut + 1 :]] = parent.pop(path[-1])
        desc = f"{_dotted(path)} renamed to {key[:cut] + key[cut + 1:]!r}"
        must_refuse = True  # a misspelt key is an unknown key
    elif op == "nonfinite" and isinstance(value, (int, float)) and not isinstance(value, bool):
        new = draw(st.sampled_from([math.nan, math.inf, -math.inf]))
        _set(tree, path, new)
        desc = f"{_dotted(path)} = {new}"
        must_refuse = True  # no key accepts a non-finite number
    elif op == "resize" and isinstance(value, list) and value:
        new = value[:-1] if draw(st.booleans()) else value + [value[-1]]
        _set(tree, path, new)
        desc = f"{_dotted(path)} length {len(value)} -> {len(new)}"
    elif op == "nest":
        _set(tree, path, [value] if draw(st.booleans()) else {"kind": value})
        desc = f"{_dotted(path)} wrapped"
    else:
        new = draw(scalar_values())
        _set(tree, path, new)
        desc = f"{_dotted(path)} = {new!r:.60}"
    return tree, desc, must_refuse, _dotted(path)


@st.composite
def text_mutation(draw, text: str):
    """(bytes, description): a change of the YAML text itself."""
    op = draw(st.sampled_from(["truncate", "insert", "dup_line", "nonstring_key", "non_utf8", "alias", "tabs"]))
    lines = text.splitlines(keepends=True)
    if op == "truncate":
        n = draw(st.integers(0, len(text)))
        return text[:n].encode(), f"truncated at {n}"
    if op == "insert":
        n = draw(st.integers(0, len(text)))
        s = draw(st.sampled_from([":", "- ", "[", "{", "}", "&a ", "*a", "!!python/object:os.system ", "\n  x: 1\n",
                                  "\x00", "'", '"', "%YAML 1.1\n", "---\n", "? "]))
        return (text[:n] + s + text[n:]).encode(), f"inserted {s!r} at {n}"
    if op == "dup_line" and lines:
        i = draw(st.integers(0, len(lines) - 1))
        return "".join(lines[: i + 1] + lines[i:]).encode(), f"line {i + 1} duplicated"
    if op == "nonstring_key":
        return ("1: a\n" + text).encode(), "a non-string top-level key"
    if op == "non_utf8":
        n = draw(st.integers(0, len(text)))
        return text[:n].encode() + b"\xe9\xff" + text[n:].encode(), f"non-UTF-8 bytes at {n}"
    if op == "alias":
        depth = draw(st.integers(1, 9))
        bomb = "a0: &a0 [x, x, x, x, x, x, x, x, x]\n" + "".join(
            f"a{i}: &a{i} [*a{i - 1}, *a{i - 1}, *a{i - 1}, *a{i - 1}, *a{i - 1}, *a{i - 1}, *a{i - 1}, *a{i - 1}, *a{i - 1}]\n"
            for i in range(1, depth + 1)
        )
        return (text + bomb).encode(), f"alias expansion of depth {depth}"
    return text.replace("  ", "\t", 1).encode(), "a tab in the indentation"


# ------------------------------------------------------------------ logs


def good_log_arrays(n: int = 800, seed: int = 0):
    """A synthetic but valid 6-joint UR10 log (t, q, tau) at 100 Hz."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * 0.01
    w = rng.uniform(0.3, 1.5, 6)
    q = 0.5 * np.sin(t[:, None] * w) + np.array([0, -1.57, 1.57, -1.57, -1.57, 0])
    tau = 10 * np.cos(t[:, None] * w) + rng.normal(0, 0.1, (n, 6))
    return t, q, tau


def csv_text(t, q, tau, robot="ur10") -> str:
    head = "t," + ",".join(f"q_{j}" for j in range(1, 7)) + "," + ",".join(f"tau_{j}" for j in range(1, 7))
    rows = [",".join(f"{x:.9g}" for x in (t[k], *q[k], *tau[k])) for k in range(len(t))]
    return "\n".join([f"# robot: {robot}", head, *rows]) + "\n"


def npz_bytes(**arrays) -> bytes:
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    return buf.getvalue()


@st.composite
def log_case(draw):
    """(file name, bytes, description) of a mutated CSV or NPZ log."""
    n = draw(st.sampled_from([800, 300, 40, 3, 1]))
    t, q, tau = good_log_arrays(n, seed=draw(st.integers(0, 3)))
    fmt = draw(st.sampled_from(["csv", "npz"]))
    op = draw(st.sampled_from(["none", "nan", "shuffle", "drop_col", "truncate", "text", "dtype", "rename",
                               "shape", "robot", "huge_t", "non_utf8", "nan", "truncate", "text"]))
    desc = f"{fmt} n={n} {op}"
    if fmt == "csv":
        text = csv_text(t, q, tau, robot=draw(st.sampled_from(["ur10", "ur10", "nope", ""])))
        lines = text.splitlines()
        if op == "nan" and len(lines) > 3:
            lines[3] = lines[3].replace(lines[3].split(",")[1], draw(st.sampled_from(["nan", "inf", "x", ""])), 1)
        elif op == "shuffle" and len(lines) > 4:
            lines[2], lines[3] = lines[3], lines[2]
        elif op == "drop_col":
            lines = [",".join(ln.split(",")[:-1]) if not ln.startswith("#") else ln for ln in lines]
        elif op == "rename":
            lines[1] = lines[1].replace("q_3", draw(st.sampled_from(["q_9", "q3", "Q_3", "q_0"])))
        elif op == "huge_t" and len(lines) > 3:
            lines[3] = "1e308" + lines[3][lines[3].index(","):]
        data = ("\n".join(lines) + "\n").encode()
        if op == "truncate":
            data = data[: draw(st.integers(0, len(data)))]
        elif op == "non_utf8":
            data = data[:40] + b"\xff\xfe" + data[40:]
        elif op == "text":
            k = draw(st.integers(0, len(data)))
            data = data[:k] + draw(st.sampled_from([b",", b"\n", b'"', b"#", b"\x00"])) + data[k:]
        return "log.csv", data, desc
    arrays = {"t": t, "q": q, "tau": tau, "robot": np.array(draw(st.sampled_from(["ur10", "ur10", "nope"])))}
    if op == "nan":
        arrays["q"] = q.copy()
        arrays["q"][min(2, n - 1), 0] = np.nan
    elif op == "shuffle" and n > 3:
        arrays["t"] = t[::-1].copy()
    elif op == "drop_col":
        del arrays[draw(st.sampled_from(["t", "q", "tau", "robot"]))]
    elif op == "dtype":
        arrays[draw(st.sampled_from(["q", "tau", "t"]))] = np.array(["x"] * n)
    elif op == "rename":
        arrays["torque"] = arrays.pop("tau")
    elif op == "shape":
        arrays["tau"] = tau[:, :3]
    elif op == "robot":
        arrays["robot"] = np.arange(3)
    elif op == "huge_t":
        arrays["t"] = t * 1e300
    data = npz_bytes(**arrays)
    if op in ("truncate", "text", "non_utf8"):
        data = data[: draw(st.integers(0, len(data)))]
    return "log.npz", data, desc


# ------------------------------------------------------------------ outcome


def check_outcome(code: int, stderr: str, case: Case) -> list[str]:
    """The problems of one outcome (empty: the invariant holds)."""
    problems = []
    if "Traceback (most recent call last)" in stderr:
        problems.append("traceback")
    if code not in (0, 2):
        problems.append(f"exit {code}")
    if code == 2:
        errors = [ln for ln in stderr.splitlines() if ln.startswith("impctl: error: ")]
        if len(errors) != 1:
            problems.append(f"{len(errors)} error lines")
        if len(stderr) > MAX_ERROR_CHARS + 500:
            problems.append(f"error message of {len(stderr)} characters")
    if code == 0 and case.must_refuse:
        problems.append("wrong accept")
    return problems


def load_bundled(name: str) -> tuple[dict, str]:
    from impctl.resources import bundled_scenarios

    path = Path(bundled_scenarios()[name])
    text = path.read_text()
    return yaml.safe_load(text), text

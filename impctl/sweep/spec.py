"""Sweep specification: ``--grid KEY=v1,v2,...``, ``--random KEY=DIST``, ``--samples N``, ``--seeds N``
→ an ordered list of :class:`Variant` (each a set of ``--set`` overrides plus a seed).

Order (and so the ``variant`` index): the grid's Cartesian product (first key slowest), then
the random samples, then the seeds. The random draws come from one generator seeded by the
sweep seed, drawn once and shared by every grid point (the grid is crossed with the same random
points). Values are parsed as YAML, as ``--set`` does. Distributions:

    uniform(lo, hi)      loguniform(lo, hi)      normal(mean, std)
    randint(lo, hi)      (integers lo..hi, both included)      choice(a, b, ...)
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import yaml

from ..exceptions import ImpctlError

DISTRIBUTIONS = ("uniform", "loguniform", "normal", "randint", "choice")


@dataclass(frozen=True)
class Variant:
    """One run of the sweep: ``index`` (0-based order), ``values`` {key: value} of the swept
    keys, ``seed``; ``variant_id`` a stable hash of the scenario, the overrides and the seed."""

    index: int
    values: dict
    seed: int
    variant_id: str

    @property
    def overrides(self) -> list[str]:
        return [f"{k}={json.dumps(v)}" for k, v in self.values.items()]


@dataclass(frozen=True)
class SweepSpec:
    grid: dict = field(default_factory=dict)        # key -> list of values
    random: dict = field(default_factory=dict)      # key -> (distribution, params)
    samples: int = 1
    seeds: int = 1
    base_seed: int = 0
    fixed: tuple = ()                               # --set overrides applied to every variant

    def to_json(self) -> dict:
        return {"grid": self.grid, "random": {k: [d, list(p)] for k, (d, p) in self.random.items()},
                "samples": self.samples, "seeds": self.seeds, "base_seed": self.base_seed,
                "fixed": list(self.fixed)}


def split_values(text: str) -> list[str]:
    """Split on commas that are not inside brackets or quotes: ``1,[2,3],'a,b'`` → 3 items."""
    out, depth, quote, cur = [], 0, "", []
    for ch in text:
        if quote:
            cur.append(ch)
            if ch == quote:
                quote = ""
            continue
        if ch in "'\"":
            quote = ch
        elif ch in "[{(":
            depth += 1
        elif ch in "]})":
            depth -= 1
        elif ch == "," and depth == 0:
            out.append("".join(cur).strip())
            cur = []
            continue
        cur.append(ch)
    out.append("".join(cur).strip())
    return out


def _parse_value(text: str, where: str):
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ImpctlError(f"{where}: value {text!r} is not valid YAML ({exc})") from None


def _key_and_text(item: str, flag: str) -> tuple[str, str]:
    if "=" not in item:
        raise ImpctlError(f"{flag} expects KEY=..., got {item!r}")
    key, _, text = item.partition("=")
    key = key.strip()
    if not key or not all(key.split(".")):
        raise ImpctlError(f"{flag}: malformed key {key!r} (expected dotted.key.path)")
    return key, text


def parse_grid(items: list[str]) -> dict:
    grid: dict = {}
    for item in items:
        key, text = _key_and_text(item, "--grid")
        if key in grid:
            raise ImpctlError(f"--grid {key}: given twice")
        values = [_parse_value(v, f"--grid {key}") for v in split_values(text)]
        if not values or any(v == "" or v is None and text.strip() == "" for v in values):
            raise ImpctlError(f"--grid {key}: expected KEY=v1,v2,..., got {item!r}")
        grid[key] = values
    return grid


_DIST = re.compile(r"^\s*([a-z]+)\s*\((.*)\)\s*$")


def parse_random(items: list[str]) -> dict:
    out: dict = {}
    for item in items:
        key, text = _key_and_text(item, "--random")
        m = _DIST.match(text)
        if not m or m.group(1) not in DISTRIBUTIONS:
            raise ImpctlError(f"--random {key}: expected DIST(params) with DIST one of "
                              f"{', '.join(DISTRIBUTIONS)}, e.g. uniform(1000, 20000); got {text!r}")
        name = m.group(1)
        params = [_parse_value(v, f"--random {key}") for v in split_values(m.group(2))]
        if name != "choice":
            if len(params) != 2 or not all(isinstance(p, (int, float)) and not isinstance(p, bool)
                                           and math.isfinite(p) for p in params):
                raise ImpctlError(f"--random {key}: {name} needs two finite numbers, got {m.group(2)!r}")
            lo, hi = params
            if name in ("uniform", "loguniform", "randint") and not lo <= hi:
                raise ImpctlError(f"--random {key}: {name}(lo, hi) needs lo <= hi, got {lo}, {hi}")
            if name == "loguniform" and not lo > 0:
                raise ImpctlError(f"--random {key}: loguniform needs lo > 0, got {lo}")
            if name == "normal" and not hi >= 0:
                raise ImpctlError(f"--random {key}: normal(mean, std) needs std >= 0, got {hi}")
            if name == "randint" and not (float(lo).is_integer() and float(hi).is_integer()):
                raise ImpctlError(f"--random {key}: randint needs integers, got {lo}, {hi}")
        elif not params:
            raise ImpctlError(f"--random {key}: choice needs at least one value")
        if key in out:
            raise ImpctlError(f"--random {key}: given twice")
        out[key] = (name, tuple(params))
    return out


def _draw(rng: np.random.Generator, name: str, params: tuple):
    if name == "uniform":
        return float(rng.uniform(params[0], params[1]))
    if name == "loguniform":
        return float(math.exp(rng.uniform(math.log(params[0]), math.log(params[1]))))
    if name == "normal":
        return float(rng.normal(params[0], params[1]))
    if name == "randint":
        return int(rng.integers(int(params[0]), int(params[1]) + 1))
    return params[int(rng.integers(len(params)))]


def make_spec(grid: Sequence[str] = (), random: Sequence[str] = (), samples: int | None = None, seeds: int = 1,
              base_seed: int = 0, fixed: Sequence[str] = ()) -> SweepSpec:
    g, r = parse_grid(list(grid)), parse_random(list(random))
    both = sorted(set(g) & set(r))
    if both:
        raise ImpctlError(f"key {both[0]!r} is given both in --grid and --random")
    if samples is None:
        samples = 1
    elif not r:
        raise ImpctlError("--samples needs at least one --random KEY=DIST")
    if int(samples) < 1 or int(seeds) < 1:
        raise ImpctlError(f"--samples and --seeds must be >= 1, got {samples} and {seeds}")
    return SweepSpec(g, r, int(samples), int(seeds), int(base_seed), tuple(fixed))


def variants(spec: SweepSpec, scenario_digest: str) -> list[Variant]:
    """Every variant of ``spec``, in order; ``scenario_digest`` (the scenario's path and text)
    enters the ids so that a changed scenario re-runs on resume."""
    rng = np.random.default_rng([spec.base_seed, 0x5EE9])
    draws = [{k: _draw(rng, d, p) for k, (d, p) in spec.random.items()} for _ in range(spec.samples)]
    keys = list(spec.grid)
    out = []
    index = 0
    for combo in itertools.product(*(spec.grid[k] for k in keys)):
        for drawn in draws:
            for s in range(spec.seeds):
                values = {**dict(zip(keys, combo)), **drawn}
                seed = spec.base_seed + s
                ident = json.dumps({"scenario": scenario_digest, "values": values, "fixed": list(spec.fixed),
                                    "seed": seed}, sort_keys=True, default=str)
                vid = hashlib.sha1(ident.encode()).hexdigest()[:12]
                out.append(Variant(index, values, seed, vid))
                index += 1
    return out

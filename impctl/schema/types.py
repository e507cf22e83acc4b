"""Building blocks of the scenario schema: the strict section base class and value types.

Every section of a scenario is a :class:`Section`: a frozen pydantic model that refuses
unknown keys and scalars where a mapping is expected. Value types (numbers, vectors,
choices) carry their own error messages (``expected a number, got str 'long'``, ``expected a
list of 3 numbers, got ...``); :mod:`impctl.schema.errors` turns pydantic's errors into one
:class:`~impctl.exceptions.ScenarioError` naming the key path.

Custom errors raise :func:`fail` (a ``PydanticCustomError`` whose ``ctx`` holds the finished
``message`` and, optionally, a ``subpath`` that the translator appends to the error's location,
e.g. the unknown key inside a mapping).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Mapping, Sequence
from typing import Annotated, Any, ClassVar

from pydantic import (
    AllowInfNan,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    PlainSerializer,
    Strict,
    WithJsonSchema,
    model_validator,
)
from pydantic_core import PydanticCustomError, core_schema

MAX_DESCRIBE_CHARS = 120
"""A value quoted in an error message is cut to this many characters (messages stay short)."""


def describe(value: Any) -> str:
    """A short description of a value found in a scenario, for error messages."""
    if isinstance(value, Mapping):
        return "a mapping"
    if isinstance(value, (list, tuple)):
        if len(value) <= 8:
            text = f"a list of {len(value)} items {list(value)!r}"
            return text if len(text) <= MAX_DESCRIBE_CHARS else f"a list of {len(value)} items"
        return f"a list of {len(value)} items"
    if value is None:
        return "null"
    text = f"{type(value).__name__} {value!r}"
    return text if len(text) <= MAX_DESCRIBE_CHARS else text[: MAX_DESCRIBE_CHARS - 4] + " ..."


def fail(message: str, subpath: Sequence[str | int] = ()) -> PydanticCustomError:
    """A schema error with a finished message (``subpath``: keys below the failing location)."""
    return PydanticCustomError("impctl", "{message}", {"message": message, "subpath": tuple(subpath)})


# --- frozen free-form values (component params) ----------------------------------------------------
class FrozenDict(Mapping[str, Any]):
    """An immutable, hashable mapping: the free-form parts of a scenario (component params)."""

    __slots__ = ("_data", "_hash")

    def __init__(self, data: Mapping[str, Any] = ()):  # type: ignore[assignment]
        self._data = dict(data)
        self._hash: int | None = None

    def __getitem__(self, key: str) -> Any:
        return self._data[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._data)

    def __len__(self) -> int:
        return len(self._data)

    def __hash__(self) -> int:
        if self._hash is None:
            self._hash = hash(tuple(sorted(self._data.items())))
        return self._hash

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Mapping) and dict(self._data) == dict(other)

    def __repr__(self) -> str:
        return f"FrozenDict({self._data!r})"

    @classmethod
    def __get_pydantic_core_schema__(cls, source: Any, handler: Any) -> Any:
        # values arrive frozen by the field's BeforeValidator; serialised back to plain data
        return core_schema.no_info_after_validator_function(
            freeze,
            core_schema.dict_schema(core_schema.str_schema(), core_schema.any_schema()),
            serialization=core_schema.plain_serializer_function_ser_schema(thaw),
        )


def freeze(value: Any) -> Any:
    """Mappings → :class:`FrozenDict`, lists → tuples, recursively."""
    if isinstance(value, Mapping):
        return FrozenDict({k: freeze(v) for k, v in value.items()})
    if isinstance(value, (list, tuple)):
        return tuple(freeze(v) for v in value)
    return value


def thaw(value: Any) -> Any:
    """The inverse of :func:`freeze`: plain dicts and lists (what YAML gives and components take)."""
    if isinstance(value, Mapping):
        return {k: thaw(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [thaw(v) for v in value]
    return value


def _free_mapping(value: Any) -> Any:
    if value is None:
        return FrozenDict()
    if not isinstance(value, Mapping):
        raise fail(f"expected a mapping, got {describe(value)}")
    for key in value:
        if not isinstance(key, str):
            raise fail(f"keys must be strings, got {describe(key)}")
    check_finite_tree(value)
    return freeze(value)


Params = Annotated[
    FrozenDict,
    BeforeValidator(_free_mapping),
    PlainSerializer(thaw),
    WithJsonSchema({"type": "object"}),
]
"""A free-form mapping (a component's parameters, checked against the component elsewhere)."""


# --- numbers and vectors ---------------------------------------------------------------------------
def _number(value: Any, *, integer: bool = False) -> Any:
    ok = isinstance(value, int) if integer else isinstance(value, (int, float))
    if isinstance(value, bool) or not ok:
        raise fail(f"expected {'an integer' if integer else 'a number'}, got {describe(value)}")
    if not integer and not math.isfinite(value):
        raise fail(f"expected a finite number, got {value}")
    return value


def non_finite_path(value: Any, path: tuple[str | int, ...] = ()) -> tuple[tuple[str | int, ...], float] | None:
    """The key path (below ``value``) and value of the first NaN or ±inf number in a free-form tree
    (mappings, lists, numbers), or None when every number in it is finite.

    No key of a scenario accepts a non-finite number: a limit that may be absent is ``null``
    (e.g. ``plant.actuator_bandwidth_hz: null`` is an ideal actuator), never ``.inf``. The typed
    keys refuse them in :data:`Float` and :func:`check_vector`; the free-form parts (component
    ``params``, ``reference``, ``friction``) are walked with this function.
    """
    if isinstance(value, float) and not math.isfinite(value):
        return path, value
    if isinstance(value, Mapping):
        items: Any = value.items()
    elif isinstance(value, (list, tuple)):
        items = enumerate(value)
    else:
        return None
    for key, item in items:
        found = non_finite_path(item, (*path, key))
        if found is not None:
            return found
    return None


def check_finite_tree(value: Any, prefix: Sequence[str | int] = ()) -> None:
    """Raise a schema error at the first non-finite number of a free-form tree (see :func:`non_finite_path`)."""
    found = non_finite_path(value)
    if found is not None:
        where, bad = found
        raise fail(f"expected a finite number, got {bad}; no key accepts NaN or infinity (null where a "
                   "limit may be absent)", subpath=(*prefix, *where))


Float = Annotated[float, BeforeValidator(_number), Strict(), AllowInfNan(False)]
Int = Annotated[int, BeforeValidator(lambda v: _number(v, integer=True)), Strict()]
PositiveFloat = Annotated[Float, Field(gt=0)]
NonNegFloat = Annotated[Float, Field(ge=0)]
PositiveInt = Annotated[Int, Field(gt=0)]
NonNegInt = Annotated[Int, Field(ge=0)]


def _bool(value: Any) -> Any:
    if not isinstance(value, bool):
        raise fail(f"expected true or false, got {describe(value)}")
    return value


def _string(value: Any) -> Any:
    if not isinstance(value, str):
        raise fail(f"expected a string, got {describe(value)}")
    return value


Bool = Annotated[bool, BeforeValidator(_bool), Strict()]
Str = Annotated[str, BeforeValidator(_string), Strict()]


def _is_number(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def check_vector(value: Any, n: int | None = None, *, allow_scalar: bool = False) -> Any:
    """``value`` as a tuple of finite floats (or a float when ``allow_scalar``); custom errors."""
    if allow_scalar and _is_number(value):
        if not math.isfinite(value):
            raise fail(f"expected a finite number, got {value}")
        return float(value)
    if not isinstance(value, (list, tuple)) or not all(_is_number(x) for x in value):
        want = f"a list of {n} numbers" if n else "a list of numbers"
        if allow_scalar:
            want += " or one number"
        raise fail(f"expected {want}, got {describe(value)}")
    if n is not None and len(value) != n:
        raise fail(f"expected {n} values, got {len(value)}")
    if not all(math.isfinite(x) for x in value):
        raise fail("values must be finite")
    return tuple(float(x) for x in value)


def _vector_schema(n: int | None, allow_scalar: bool) -> dict:
    arr: dict[str, Any] = {"type": "array", "items": {"type": "number"}}
    if n is not None:
        arr.update(minItems=n, maxItems=n)
    return {"anyOf": [{"type": "number"}, arr]} if allow_scalar else arr


def vector(n: int | None = None, *, allow_scalar: bool = False) -> Any:
    """A list of ``n`` finite numbers (any length when ``n`` is None), or one number if allowed.

    Sizes that depend on the robot (joint counts) are checked when the robot is known
    (:func:`impctl.build.check`), not here.
    """
    base: Any = float | tuple[float, ...] if allow_scalar else tuple[float, ...]
    return Annotated[
        base,
        BeforeValidator(lambda v: check_vector(v, n, allow_scalar=allow_scalar)),
        WithJsonSchema(_vector_schema(n, allow_scalar)),
    ]


Vector3 = vector(3)
Vector = vector()
ScalarOrVector = vector(allow_scalar=True)


def _matrix3(value: Any) -> Any:
    if not isinstance(value, (list, tuple)) or len(value) != 3:
        raise fail("expected a 3x3 matrix (3 rows of 3 numbers)")
    return tuple(check_vector(row, 3) for row in value)


Matrix3 = Annotated[
    tuple[tuple[float, float, float], tuple[float, float, float], tuple[float, float, float]],
    BeforeValidator(_matrix3),
    WithJsonSchema({"type": "array", "minItems": 3, "maxItems": 3, "items": _vector_schema(3, False)}),
]


class _LazyEnum:
    """JSON Schema ``enum`` of a choice whose values come from a function (read at export time)."""

    def __init__(self, values: Callable[[], Sequence[str]]):
        self.values = values

    def __get_pydantic_json_schema__(self, schema: Any, handler: Any) -> dict:
        return {"type": "string", "enum": list(self.values())}


def choice(values: Sequence[str] | Callable[[], Sequence[str]]) -> Any:
    """A string from ``values``: a sequence, or a function giving it (read when a value is checked
    or the schema exported, so the schema need not import the module that owns the names).

    Error: ``got 'leapfrog'; accepted: semi_implicit_euler, rk4``.
    """

    def accepted() -> list[str]:
        return list(values() if callable(values) else values)

    def check(value: Any) -> Any:
        if not isinstance(value, str):
            raise fail(f"expected a string, got {describe(value)}")
        if value not in accepted():
            raise fail(f"got {value!r}; accepted: {', '.join(accepted())}")
        return value

    return Annotated[str, BeforeValidator(check), _LazyEnum(accepted)]


# --- the section base class ------------------------------------------------------------------------
class Section(BaseModel):
    """A scenario section: frozen, strict keys, a mapping (``null`` reads as an empty mapping).

    Subclasses declare fields with defaults; ``NULL_IS_EMPTY = False`` refuses ``null``.
    """

    model_config = ConfigDict(extra="forbid", frozen=True, validate_default=False)
    NULL_IS_EMPTY: ClassVar[bool] = True

    @model_validator(mode="before")
    @classmethod
    def _strict_mapping(cls, data: Any) -> Any:
        if isinstance(data, cls):
            return data
        keys = ", ".join(sorted(cls.model_fields))
        if data is None and cls.NULL_IS_EMPTY:
            return {}
        if not isinstance(data, Mapping):
            raise fail(f"expected a mapping with keys [{keys}], got {describe(data)}")
        for key in data:
            if not isinstance(key, str):
                raise fail(f"keys must be strings, got {describe(key)}; accepted keys here: {keys}")
        unknown = sorted(set(data) - set(cls.model_fields))
        if unknown:
            raise fail(f"unknown key; accepted keys here: {keys}", subpath=(unknown[0],))
        return data

"""Named tuples whose fields' annotations give each field's type and shape, and the tuples they allocate.

The compiled code takes its state as named tuples of arrays and scalars (numba types them by their
values). Writing each one's allocation by hand, argument by argument, lets two arrays of one type
in the wrong order pass silently. Here a tuple class annotates every field with a text spec and
:func:`allocate` builds it by keyword from the specs:

- ``f8``, ``i8``, ``b1``: a scalar (0.0, 0, False);
- ``f8[N,3]``, ``i8[M,N]``, ``b1[N]``: a zeroed array of that dtype, each size a number or a name
  given to :func:`allocate` (``N``, ``3N``, ``N+1``: the sizes of the names allowed);
- ``i4[2:2]``: a strided view (every second element of a zeroed array of 4), the type of mjData's
  ``warning.number``;
- ``fn``: a value :func:`allocate` must be given.
"""

from __future__ import annotations

import numpy as np

_SCALARS = {"f8": 0.0, "i8": 0, "b1": False}


def field_specs(cls) -> dict[str, str]:
    """``{field: spec}`` of a named tuple class, in field order (a ``typing.ForwardRef`` or text)."""
    hints = cls.__annotations__
    return {name: str(getattr(hints[name], "__forward_arg__", hints[name])).strip("'\"") for name in cls._fields}


def _size(text: str, sizes: dict) -> int:
    text = text.strip()
    if text.isdigit():
        return int(text)
    if text in sizes:
        return int(sizes[text])
    if text.endswith("+1") and text[:-2] in sizes:
        return int(sizes[text[:-2]]) + 1
    if text[:1].isdigit() and text.lstrip("0123456789") in sizes:
        return int(text[: len(text) - len(text.lstrip("0123456789"))]) * int(sizes[text.lstrip("0123456789")])
    raise ValueError(f"size {text!r}: not a number or one of {sorted(sizes)}")


def zero(spec: str, sizes: dict):
    """The zero value of one field spec (module docstring) for the named ``sizes``."""
    if spec in _SCALARS:
        return _SCALARS[spec]
    dtype, bracket, dims = spec.partition("[")
    if not bracket:
        raise ValueError(f"field spec {spec!r} needs a value (it is not a scalar or an array)")
    if dims == "2:2]":
        return np.zeros(4, dtype=np.dtype(dtype))[::2]
    return np.zeros(tuple(_size(d, sizes) for d in dims.rstrip("]").split(",")), dtype=np.dtype(dtype))


def allocate(cls, sizes: dict, **values):
    """An instance of the named tuple ``cls``: every field of ``values`` as given, every other the
    zero of its spec for ``sizes`` (e.g. ``{"N": 6}``)."""
    unknown = set(values) - set(cls._fields)
    if unknown:
        raise TypeError(f"{cls.__name__} has no field {sorted(unknown)[0]!r}")
    return cls(**{name: values[name] if name in values else zero(spec, sizes)
                  for name, spec in field_specs(cls).items()})


def mismatches(instance, sizes: dict | None = None) -> list[str]:
    """The fields of a named tuple whose value does not have its spec's type: the scalar kind, the
    array's dtype and dimensions, and (where ``sizes`` names them) its sizes; ``[]`` when all do."""
    out = []
    for name, spec in field_specs(type(instance)).items():
        value = getattr(instance, name)
        if spec == "fn":
            continue
        if spec in _SCALARS:
            kind = {"f8": float, "i8": int, "b1": bool}[spec]
            if not isinstance(value, kind) or (kind is int and isinstance(value, bool)):
                out.append(f"{name}: {type(value).__name__}, not {spec}")
            continue
        want = zero(spec, {k: 1 for k in "NM"} | (sizes or {}))
        if not isinstance(value, np.ndarray) or value.dtype != want.dtype or value.ndim != want.ndim:
            got = f"{value.dtype}[{value.ndim}-D]" if isinstance(value, np.ndarray) else type(value).__name__
            out.append(f"{name}: {got}, not {spec}")
        elif sizes and spec != "i4[2:2]":
            dims = spec.partition("[")[2].rstrip("]").split(",")
            for axis, d in enumerate(dims):
                named = d.strip().replace("+1", "").lstrip("0123456789")
                if named in sizes and value.shape[axis] != _size(d, sizes):
                    out.append(f"{name}: shape {value.shape}, not {spec} with {sizes}")
                    break
    return out

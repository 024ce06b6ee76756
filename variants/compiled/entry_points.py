"""The registry of compiled entry points: every compiled function called from Python,
with the argument types of every call.

A function compiled by :func:`~dmpbench.variants.compiled.jit.jit` with ``signatures``
is an entry point; without them it is called only from compiled code (numba links it
into its callers).  :func:`warm` loads the machine code of entry points from the on-disk
cache (compiling it, once per machine, when it is not there) without calling them:
``dmpbench compile`` warms every entry point, a variant the entry points of the modules
its steps call (in ``fit``/``start``, so that no step compiles).  The signatures are
numba's type strings, built from the shorthands below (arrays are C-contiguous, as
every caller passes them); tests/test_compiled_sources.py checks that every compiled
function a Python function calls is registered and that the built-in variants' cells
call no entry point with other types.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from importlib import import_module
from types import ModuleType
from typing import Any

from numba.core import sigutils

#: Argument types of the signatures: scalars, C-contiguous arrays of 1-3 dimensions,
#: integer arrays, and a tuple of five floats.
FLOAT, INT, BOOL = "float64", "int64", "boolean"
ARRAY1, ARRAY2, ARRAY3 = "float64[::1]", "float64[:, ::1]", "float64[:, :, ::1]"
INT_ARRAY1, INT_ARRAY2 = "int64[::1]", "int64[:, ::1]"
FLOAT_TUPLE5 = "UniTuple(float64, 5)"


def signature(*types: str) -> str:
    """The signature string of a call with arguments of ``types`` (return type inferred)."""
    return "(" + "".join(f"{t}, " for t in types) + ")"


@dataclass
class EntryPoint:
    """A compiled function called from Python, and the signatures it is called with.

    Attributes
    ----------
    function : numba dispatcher
        The compiled function (the plain function when the JIT is disabled).
    signatures : tuple of str
        Its argument types per call, as :func:`signature` writes them.
    """

    function: Any
    signatures: tuple[str, ...]
    _parsed: list[tuple[Any, ...]] = field(default_factory=list, repr=False)
    _loaded: bool = field(default=False, repr=False)

    @cached_property
    def module(self) -> str:
        """The module that defines the function."""
        return str(getattr(self.function, "py_func", self.function).__module__)

    @property
    def name(self) -> str:
        """``module.qualname`` of the function."""
        py_func = getattr(self.function, "py_func", self.function)
        return f"{self.module}.{py_func.__qualname__}"

    def argument_types(self) -> list[tuple[Any, ...]]:
        """The signatures as tuples of numba types (parsed once)."""
        if not self._parsed:
            self._parsed[:] = [tuple(sigutils.normalize_signature(s)[0]) for s in self.signatures]
        return self._parsed

    def load(self) -> None:
        """Load (or compile) the machine code of every signature, once per process.

        A no-op without the JIT, and after the first call: a dispatcher keeps what it
        loaded, so a variant's every ``fit`` need not ask numba again.
        """
        compile_ = getattr(self.function, "compile", None)
        if compile_ is None or self._loaded:
            return
        for types in self.argument_types():
            compile_(types)  # the tuple of types, as a call would: the cache's index key
        self._loaded = True


#: Every entry point, in definition order.
ENTRY_POINTS: list[EntryPoint] = []


def register(function: Any, signatures: tuple[str, ...]) -> None:
    """Add ``function`` to :data:`ENTRY_POINTS` with its ``signatures`` (:func:`jit` does)."""
    ENTRY_POINTS.append(EntryPoint(function, signatures))


def warm(*modules: ModuleType) -> int:
    """Load the entry points defined in ``modules`` (every entry point when none).

    Returns
    -------
    int
        The number of signatures loaded or compiled (each is cheap once loaded).
    """
    names = {m.__name__ for m in modules}
    count = 0
    for entry in ENTRY_POINTS:
        if not names or entry.module in names:
            entry.load()
            count += len(entry.signatures)
    return count


class NativeCall:
    """An entry point's machine code, called without numba's type dispatch.

    A call of a numba dispatcher finds the machine code for the types of its arguments
    (about 250 instructions per argument) before the compiled wrapper converts them;
    :attr:`call` is that wrapper itself once :meth:`resolve` found exactly one compiled
    signature, else the function (the dispatcher, or the plain function without the JIT).
    Nothing checks the arguments of :attr:`call`: pass exactly the signature's types
    (C-contiguous float64 arrays made by the caller itself, Python floats), as the step
    of a variant does with its own packed arrays.

    Parameters
    ----------
    function : numba dispatcher or function
        The entry point.
    """

    __slots__ = ("call", "function")

    def __init__(self, function: Any) -> None:
        self.function = function
        self.call = function

    def __reduce__(self) -> tuple[Any, tuple[str, str]]:
        """Pickled by the function's module and name (its machine code is not picklable)."""
        py_func = getattr(self.function, "py_func", self.function)
        return (_native_call, (py_func.__module__, py_func.__qualname__))

    def __deepcopy__(self, memo: dict[int, Any]) -> NativeCall:
        return self  # nothing to copy: the same machine code

    def resolve(self) -> None:
        """Call the machine code directly from now on, if it is loaded and has one signature."""
        overloads = getattr(self.function, "overloads", None)
        if overloads is not None and len(overloads) == 1:
            (compiled,) = overloads.values()
            self.call = compiled.entry_point
        else:
            self.call = self.function


def _native_call(module: str, name: str) -> NativeCall:
    """The :class:`NativeCall` of the entry point ``module.name`` (unpickling), resolved."""
    call = NativeCall(getattr(import_module(module), name))
    call.resolve()
    return call

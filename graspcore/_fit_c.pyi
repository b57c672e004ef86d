"""Type stub of the compiled module (Cython; see the .pyx and its Python front)."""

from typing import Any

def __getattr__(name: str) -> Any: ...

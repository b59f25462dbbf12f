# OpenUSD's modules (Usd, UsdGeom, UsdPhysics, Gf, Sdf, ...) load compiled bindings at import time and usd-core
# ships no type stubs: every name they export is untyped to a type checker.
from typing import Any

def __getattr__(name: str) -> Any: ...

# MuJoCo's bindings are compiled (pybind11) and ship no type stubs, so a type checker sees none of the names its
# __init__ star-imports from them (MjModel, MjData, mj_step, ...). This stub says what is true: every attribute
# exists and is untyped. Submodules written in Python (mujoco.batch, mujoco.egl, ...) are still read from source.
from typing import Any

def __getattr__(name: str) -> Any: ...

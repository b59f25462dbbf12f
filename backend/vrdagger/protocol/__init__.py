"""The binary data-plane protocol (docs/protocol.md). Imports nothing else of vrdagger.

The codec is `vrdagger.protocol.frames`; this package re-exports its index (its `__all__`) unchanged.
"""

from vrdagger.protocol.frames import *  # noqa: F403
from vrdagger.protocol.frames import __all__ as __all__

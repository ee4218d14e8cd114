"""hetform: design and certification of formations with heterogeneous sensing.

The package follows one direction of flow::

    spec (load + validate) -> shape (realizations) -> structure (rigidity,
    persistence, leaders, merge order) -> dynamics -> synthesis -> report -> cli

Modules only import modules earlier in that chain.
"""

__version__ = "0.1.0"

__all__ = ["__version__"]

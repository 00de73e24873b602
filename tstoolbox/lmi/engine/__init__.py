"""The engine floor: problem, program, pipeline, scaling, options, bisection, certificate, svec.

Knows nothing of any theorem (tests/test_layers.py).
"""

__all__: list[str] = []

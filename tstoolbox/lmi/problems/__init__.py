"""The theorems, one per module, each on the engine and the blocks (tests/test_layers.py).
"""

__all__: list[str] = []

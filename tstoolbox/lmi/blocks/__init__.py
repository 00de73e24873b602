"""The inequality vocabulary: region LMIs and combinations, relaxations, bounds, lemmas, the
membership law. Built on the engine; never imports a theorem (tests/test_layers.py).
"""

__all__: list[str] = []

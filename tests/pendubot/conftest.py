"""Shared, once-per-session pendubot results (the design takes a few seconds)."""

from __future__ import annotations

import pendubot
import pytest


@pytest.fixture(scope="session")
def design() -> pendubot.PaperDesign:
    return pendubot.paper_design()


@pytest.fixture(scope="session")
def pdc(design: pendubot.PaperDesign) -> pendubot.PDC:
    return pendubot.PDC(design.K, design.model)

"""Shared, once-per-session pendubot results (the design takes a few seconds)."""
# This folder is named case_pendubot, not pendubot: pytest puts tests/ on sys.path (tests/_soundness.py
# and the other top-level modules are imported from there), and a tests/pendubot folder would then be
# found as a namespace package "pendubot" before the installed case package (tests/test_import_layout.py).

from __future__ import annotations

import pendubot
import pytest

# With --doctest-modules pytest would import this file a second time, as a plain module named
# "conftest" that clashes with tests/codegen/conftest.py when both folders are collected in one
# run. Conftest loading itself is not affected.
collect_ignore = ["conftest.py"]


@pytest.fixture(scope="session")
def design() -> pendubot.PaperDesign:
    return pendubot.paper_design()


@pytest.fixture(scope="session")
def pdc(design: pendubot.PaperDesign) -> pendubot.PDC:
    return pendubot.PDC(design.K, design.model)


@pytest.fixture(scope="session")
def certified() -> pendubot.CertifiedDesign:
    return pendubot.certified_design()


@pytest.fixture(scope="session")
def box() -> object:
    """The robust (box) design: about 30 s on the shared machine, once per session (the
    robust-design and firmware tests share it)."""
    from pendubot.robust_design import box_design

    return box_design()


@pytest.fixture(scope="session")
def robust_delay() -> object:
    """`pendubot.robust_design()`: the 27 box robots with one sample of computation delay,
    d = 0.2 m, whose header is committed: about 6 s CPU, once per session."""
    import warnings

    from pendubot.robust_design import robust_design

    from tstoolbox.errors import FragileDesignWarning

    with warnings.catch_warnings():  # its kappa(X) ~ 1e9 (robust_design.py says so)
        warnings.simplefilter("ignore", category=FragileDesignWarning)
        return robust_design()

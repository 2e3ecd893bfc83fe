import pytest

import hydrorig as hr


@pytest.fixture(scope="session")
def pset():
    """The shipped thesis set (Appendix C + current-mode amplifier, Table 3.2 Te)."""
    return hr.load_params("thesis")

import pytest

import hydrorig as hr


@pytest.fixture(scope="session")
def thesis():
    return hr.load_params("thesis")

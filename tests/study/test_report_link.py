"""The reproduction report links the architecture study's chapter when it is beside the report
(``hydrorig reproduce --with-study`` writes it into OUT/study)."""

from __future__ import annotations

from hydrorig.cli import study as cli
from hydrorig.report.html import STUDY_CHAPTER, _environment, study_link
from hydrorig.study import LOADS, TASKS


def test_no_study_no_link(tmp_path):
    assert study_link(tmp_path) is None


def test_link_and_the_step_efficiencies(tmp_path):
    html = tmp_path / STUDY_CHAPTER
    html.parent.mkdir(parents=True)
    html.write_text("<html></html>")
    html.with_suffix(".csv").write_text(
        "entry,task,load,backpressure,status,efficiency\n"
        "pump-controlled,step,constant,5.18 MPa,ok,0.66\n"
        "pump-controlled,step,constant,12.11 MPa,ok,0.77\n"
        "load-sensing,all,all,-,circuit not available,\n"
    )
    got = study_link(tmp_path)
    assert got == {
        "href": "study/architectures.html",
        "rows": [{"entry": "pump-controlled", "efficiency": 0.66}, {"entry": "load-sensing", "efficiency": None}],
    }
    _environment().get_template("report.html.j2")  # the template with its study section parses


def test_the_study_choices_are_the_study_s():
    """The CLI names the tasks and loads without importing the study: the same as the study's."""
    assert cli._TASK_CHOICES["all"] == TASKS and cli._LOAD_CHOICES["both"] == LOADS

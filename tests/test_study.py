"""The paper study's definitions: the two readings of Figs. 7-8, the release case, the
files it may write."""

from __future__ import annotations

import suspension.study as study
from suspension.stochastic import DELTA_MAX, PAPER_VARIABLES


def test_the_two_readings_of_figs_7_8():
    a, b = study.damping_readings(0.05).values()
    for model, high in ((a, "R_"), (b, "Rn_")):
        assert set(model.variables) == set(PAPER_VARIABLES)
        for v in PAPER_VARIABLES:
            expected = DELTA_MAX if v.startswith(high) and not (high == "R_" and v.startswith("Rn_")) \
                else 0.05
            assert model.dispersions[v] == expected, v


def test_release_case_has_no_tire_damping_and_nothing_else_changes():
    from suspension import Parameters

    p, r = Parameters.paper().to_dict(), study.release_parameters().to_dict()
    assert {k for k in p if p[k] != r[k]} == {f"Rn_{c}" for c in study.CORNERS}
    assert all(r[f"Rn_{c}"] == 0.0 for c in study.CORNERS)


def test_planned_files_are_unique_and_inside_the_study():
    files = study.STUDY_FILES
    assert len(files) == len(set(files))
    assert all(f == "report.md" or f.split("/")[0] in ("figures", "results") for f in files)
    assert all(".." not in f and not f.startswith("/") for f in files)
    # every figure in both formats
    stems = {f.rsplit(".", 1)[0] for f in files if f.startswith("figures/")}
    assert all(f"{s}.png" in files and f"{s}.pdf" in files for s in stems)



def check_tables(report: str) -> int:
    """Every markdown table of ``report`` has as many cells per row as its separator
    (GFM splits a row at every unescaped '|': a header holding |H| once broke three
    tables of the report); returns the number of tables."""
    import re

    lines = report.splitlines()
    cells = lambda row: len(re.split(r"(?<!\\)\|", row.strip().strip("|")))  # noqa: E731
    tables = 0
    for i, line in enumerate(lines):
        if re.fullmatch(r"\|(---\|)+", line.strip()):
            tables += 1
            width = line.strip().count("---")
            assert cells(lines[i - 1]) == width, lines[i - 1]
            for row in lines[i + 1:]:
                if not row.startswith("|"):
                    break
                assert cells(row) == width, row
    return tables


def test_the_table_check_catches_a_bare_bar():
    assert check_tables("| a | b |\n|---|---|\n| 1 | 2 |\n") == 1
    import pytest

    with pytest.raises(AssertionError):
        check_tables("| a | peak |H| |\n|---|---|\n")

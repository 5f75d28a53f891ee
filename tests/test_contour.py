"""Contour figures from trials tables (pipelines/contour.py)."""

from __future__ import annotations

import matplotlib.text
import pandas as pd
import pytest

from tests.synthetic import contour_trials


def test_contour_figure_shares_one_colour_scale() -> None:
    from pipelines.contour import draw_contours

    table = contour_trials().iloc[::-1]  # panel order comes from the objective, not the rows
    table.loc[table["objective"] == "consistent J", "value"] = 0.744  # flat, at the optimum
    fig = draw_contours(table, "Figure 4.9")
    axes = [ax for ax in fig.axes if ax.get_title()]
    titles = [ax.get_title() for ax in axes]
    assert [t.split("\n")[0] for t in titles] == [
        "Counting",
        "ADAPT, consistent J",
        "ADAPT, printed J",
    ]
    assert [t.split(", ")[-1] for t in titles] == [f"{k}/20 near-optimal" for k in (2, 20, 0)]
    levels = [
        tuple(c.levels) for ax in axes for c in ax.collections if hasattr(c, "levels") and c.filled
    ]
    assert len(levels) == 3 and len(set(levels)) == 1  # one scale, from 0.1 up to the optimum
    filled = [c for ax in axes for c in ax.collections if hasattr(c, "levels") and c.filled]
    assert all(any(len(p.vertices) for p in c.get_paths()) for c in filled)  # flat studies too
    assert levels[0][0] == pytest.approx(0.1, abs=1e-4)
    assert levels[0][-1] == pytest.approx(0.744, abs=1e-4)


def test_contour_figure_draws_one_row_per_protocol_on_one_scale() -> None:
    """Text: Counting, consistent J, printed J; thesis code: Counting and printed J below theirs.
    Each panel counts near-optimal trials against its own study's optimum."""
    from pipelines.contour import draw_contours

    text = contour_trials().assign(protocol="text")
    code = text[text["objective"] != "consistent J"].assign(
        protocol="thesis_code", optimal_return=0.8, study=lambda f: "code/" + f["study"]
    )
    code.loc[code["value"] > 0.5, "value"] = 0.70  # near-optimal for 0.744, not for 0.8
    fig = draw_contours(pd.concat([text, code]), "Figure 4.21")
    axes = [ax for ax in fig.axes if ax.get_title()]
    titles = [ax.get_title().split("\n")[0] for ax in axes]
    assert titles == [
        "text: Counting",
        "text: ADAPT, consistent J",
        "text: ADAPT, printed J",
        "thesis code: Counting",
        "thesis code: ADAPT, printed J",
    ]
    assert [ax.get_title().split(", ")[-1] for ax in axes] == [
        f"{k}/20 near-optimal" for k in (2, 18, 0, 0, 0)
    ]
    boxes = [ax.get_position() for ax in axes]
    assert boxes[3].y1 < boxes[0].y0  # a second row
    assert boxes[3].x0 == pytest.approx(boxes[0].x0) and boxes[4].x0 == pytest.approx(boxes[2].x0)
    levels = {
        tuple(c.levels) for ax in axes for c in ax.collections if hasattr(c, "levels") and c.filled
    }
    assert len(levels) == 1  # one colour scale, up to the higher optimum
    assert max(next(iter(levels))) == pytest.approx(0.8, abs=1e-4)
    caption = " ".join(t.get_text() for t in fig.texts)
    assert "text 0.744, thesis code 0.8" in caption


def test_contour_variants_add_the_thesis_code_for_deep_sea_only() -> None:
    """Each contour preset's study sets: text; ADAPT also with the printed J; on Deep Sea also
    the thesis code (whose ADAPT is the printed J only)."""
    from pipelines.index import PRINTED, THESIS_CODE, contour_variants, figure_studies
    from pipelines.spec import load_group_files

    files = load_group_files(["fig4_09", "fig4_14", "fig4_15", "fig4_39"])
    assert contour_variants(files["fig4_14"]) == [  # Counting, Deep Sea N = 5
        ("text", "consistent J", []),
        ("thesis_code", "printed J", [THESIS_CODE]),
    ]
    assert contour_variants(files["fig4_15"]) == [  # ADAPT, Deep Sea N = 5
        ("text", "consistent J", []),
        ("text", "printed J", [PRINTED]),
        ("thesis_code", "printed J", [PRINTED, THESIS_CODE]),
    ]
    for figure in ("fig4_09", "fig4_39"):  # Frozen Lake, Temperature: the text only
        assert {p for p, _, _ in contour_variants(files[figure])} == {"text"}
    studies = figure_studies(["fig4_14", "fig4_15"], files, "smoke")
    assert [(panel.objective, panel.protocol) for panel in studies] == [
        ("-", "text"),
        ("-", "thesis_code"),
        ("consistent J", "text"),
        ("printed J", "text"),
        ("printed J", "thesis_code"),
    ]
    assert len({panel.study_name for panel in studies}) == 5


@pytest.mark.parametrize(
    "objectives", [["consistent J", "printed J"], ["-", "consistent J", "printed J"]]
)
def test_contour_figure_keeps_its_texts_inside_and_off_the_panels(objectives) -> None:
    """2 panels (4.29, 4.30) or 3: the colour bar's label fits in the figure, and no text (the
    marker legend) sits on a panel, hiding trials."""
    from pipelines.contour import draw_contours

    table = contour_trials()
    table = table[table["objective"].isin(objectives)].copy()
    table.loc[table["objective"] == "printed J", "value"] = -0.00182  # wide ticks (smoke 4.29)
    fig = draw_contours(table, "Figure 4.30", "profile=smoke: not evidence")
    fig.canvas.draw()  # places the axis labels and the ticks
    renderer = fig.canvas.get_renderer()
    canvas = fig.bbox
    panels = [ax.get_window_extent(renderer) for ax in fig.axes if ax.get_title()]
    assert len(panels) == len(objectives)
    texts = [t for t in fig.findobj(matplotlib.text.Text) if t.get_visible() and t.get_text()]
    for text in texts:
        box = text.get_window_extent(renderer)
        inside = canvas.x0 - 1 <= box.x0 and box.x1 <= canvas.x1 + 1 and box.y0 >= canvas.y0 - 1
        assert inside and box.y1 <= canvas.y1 + 1, f"{text.get_text()!r} leaves the figure"
    legends = [legend.get_window_extent(renderer) for legend in fig.legends]
    assert legends and not any(lg.overlaps(panel) for lg in legends for panel in panels)


def test_a_trial_wall_time_is_asked_to_told_and_empty_while_it_runs() -> None:
    from datetime import datetime, timedelta

    import optuna

    from adapt.sweeps.contour import trial_seconds

    start = datetime(2026, 12, 22, 1, 0, 0)
    done = optuna.trial.create_trial(value=1.0)
    done.datetime_start, done.datetime_complete = start, start + timedelta(seconds=90.5)
    assert trial_seconds(done) == 90.5
    running = optuna.trial.create_trial(state=optuna.trial.TrialState.RUNNING)
    running.datetime_start = start
    assert trial_seconds(running) is None

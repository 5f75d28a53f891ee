"""Figures from tables (pipelines/plot.py)."""

from __future__ import annotations

from pathlib import Path

import pytest

from adapt.run import names
from adapt.run.config import CONF_DIR
from pipelines import export, plot, spec
from pipelines.index import load_index
from tests.synthetic import deep_sea_record, synthetic_curves

# --- figures ---------------------------------------------------------------------------------


def test_draw_a_figure_from_a_table(tmp_path: Path) -> None:
    figure_spec = plot.FigureSpec(
        "g", "Figure X", panels=("optimizer.lr",), xlabel="Epochs", success=True
    )
    fig = plot.draw(figure_spec, synthetic_curves(), note="smoke")
    texts = [t.get_text() for ax in fig.axes for t in ax.get_legend().get_texts()]
    assert "ADAPT (consistent J) (n=2; 2/2 end optimal)" in texts
    assert any(t.startswith("optimal") for t in texts)
    assert [ax.get_xlabel() for ax in fig.axes] == ["Epochs", "Epochs"]
    files = plot.save(fig, "figX", tmp_path)
    assert all(p.exists() and p.stat().st_size > 1000 for p in files)


def test_every_figure_spec_points_at_a_run_group() -> None:
    """Each figure of the index is drawn from a run group whose tables the pipeline writes, with
    the spec its preset states (``pipeline.figures``)."""
    from dataclasses import fields

    index = load_index()
    assert index["figures"]
    known = {f.name for f in fields(plot.FigureSpec)} - {"group"}
    for figure, group in index["figures"].items():
        assert group in index["run_groups"] and group in index["table_groups"], figure
        figure_spec = plot.figure_spec(figure, index)
        assert figure_spec.group == group and figure_spec.title.startswith("Figure"), figure
        assert set(index["specs"][figure]) <= known, figure
    assert plot.figure_spec("fig4_36", index).group == "fig4_35"  # two figures of one group
    files = spec.load_group_files(["fig4_35"])
    assert {f: index["specs"][f] for f in ("fig4_35", "fig4_36")} == files["fig4_35"].figures
    for figure in index["contours"]:  # drawn by the contour stage, not by plot
        assert figure not in index["figures"] and index["specs"][figure]["contour"] is True
        with pytest.raises(KeyError, match="no run group"):
            plot.figure_spec(figure, index)
    assert plot.format_value("protocol.name", "text") == "text (bsuite Deep Sea, Algorithms 5/6)"
    assert plot.format_value("protocol.name", "thesis_code").startswith("thesis code")
    assert plot.natural_key("800") < plot.natural_key("10000")
    assert plot.natural_key("text", ["protocol.name"]) < plot.natural_key(
        "thesis_code", ["protocol.name"]
    )


def test_deep_sea_figures_draw_one_panel_per_protocol_in_episodes() -> None:
    """Both protocols' 10,000 episodes span the same x axis: N steps each under text, N − 1
    under the thesis code."""
    records, histories = [], {}
    for protocol, optimum in (("text", 0.99), ("thesis_code", 0.99111)):
        for seed in range(2):
            record = deep_sea_record(f"{protocol}{seed}", seed, "adapt-printed", protocol)
            steps = int(record["params"]["total_timesteps"])
            records.append(record)
            histories[record["run_id"]] = {
                "eval/exact_return": [(0, 0.0), (steps // 2, 0.5), (steps, optimum)],
                "eval/optimal_return": [(0, optimum)],
            }
    curves = export.curves_table("fig4_27", records, histories)
    fig = plot.draw(plot.figure_spec("fig4_27"), curves)
    axes = [ax for ax in fig.axes if ax.get_visible()]
    assert [ax.get_title() for ax in axes] == [
        names.protocol_captions()["text"],
        names.protocol_captions()["thesis_code"],
    ]
    for ax in axes:
        (line,) = [line for line in ax.get_lines() if line.get_linestyle() == "-"]
        assert line.get_xdata()[-1] == pytest.approx(10_000)
    texts = [t.get_text() for t in axes[1].get_legend().get_texts()]
    assert "ADAPT (printed J) (n=2; 2/2 end optimal)" in texts and "optimal (0.991)" in texts


def test_deep_sea_presets_sweep_the_protocol_with_10000_episodes_each() -> None:
    jobs = spec.expand_jobs("fig4_27", [["experiment=fig4_27", "algorithm=counting", "seed=0"]])
    by_protocol = {j.params["protocol.name"]: j.params for j in jobs}
    assert set(by_protocol) == {"text", "thesis_code"}
    assert by_protocol["text"]["env.id"] == "adapt/DeepSea-v0"
    assert by_protocol["text"]["total_timesteps"] == "90000"  # 10,000 episodes of N = 9 steps
    assert by_protocol["thesis_code"]["env.id"] == "adapt/DeepSeaThesisCode-v0"
    assert by_protocol["thesis_code"]["total_timesteps"] == "80000"  # of N − 1 steps
    index = load_index()
    deep_sea = {index["figures"][f] for f, s in index["specs"].items() if s.get("per_episode")}
    assert deep_sea == {"fig4_27", "fig4_28", "fig4_31", "fig4_32"}
    for group in deep_sea:
        preset = (CONF_DIR / "experiment" / f"{group}.yaml").read_text()
        assert "randomize_actions" not in preset and "protocol: text,thesis_code" in preset

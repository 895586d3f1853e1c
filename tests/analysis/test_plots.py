"""analysis.plots: the paper's Figure 2, every response drawn over its condition's box."""

import numpy as np

from analysis.plots import feedback_figure, figure_bytes, save_figure


def test_figure_draws_a_box_and_every_point_per_condition(seed_like):
    fig = feedback_figure(seed_like, rng=np.random.default_rng(0))
    ax = fig.axes[0]
    points = [c.get_offsets() for c in ax.collections]
    assert [len(p) for p in points] == [len(v) for v in seed_like.values()]
    for offsets, values, position in zip(points, seed_like.values(), (1, 2, 3)):
        assert sorted(offsets[:, 1]) == sorted(float(v) for v in values)
        assert np.all(np.abs(offsets[:, 0] - position) <= 0.12)
    assert [t.get_text() for t in ax.get_xticklabels()][0] == "improving\n(n = 15)"


def test_png_and_svg_are_written_and_svg_is_reproducible(tmp_path, seed_like):
    png, svg = save_figure(feedback_figure(seed_like, rng=np.random.default_rng(3)), tmp_path)
    assert png.read_bytes().startswith(b"\x89PNG\r\n\x1a\n")
    assert b"<svg" in svg.read_bytes()
    again = figure_bytes(feedback_figure(seed_like, rng=np.random.default_rng(3)), "svg")
    assert again == svg.read_bytes()

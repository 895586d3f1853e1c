"""study.robot.scoring: the picture of a greedy episode that `robot train --out` saves."""

import numpy as np

from study.robot import scoring
from study.robot.learners import make_agent


def test_the_trajectory_figure_has_a_legend_and_keeps_its_labels_inside():
    agent = make_agent("coach", np.random.default_rng(0))
    fig = scoring.trajectory_figure(agent, "follow", seed=1)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    box = fig.bbox
    labels = [ax.xaxis.label for ax in fig.axes] + [fig.axes[0].yaxis.label]
    for label in labels:
        extent = label.get_window_extent(renderer)
        assert box.x0 <= extent.x0 and extent.x1 <= box.x1 and box.y0 <= extent.y0 and extent.y1 <= box.y1, label.get_text()
    (legend,) = fig.legends
    assert [t.get_text() for t in legend.get_texts()] == ["robot's path", "start", "end"]
    extent = legend.get_window_extent(renderer)
    assert box.y0 <= extent.y0 and extent.y1 <= box.y1

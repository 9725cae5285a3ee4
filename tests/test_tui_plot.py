"""Braille plots and the plot specifications (pure functions, no app)."""

from __future__ import annotations

import numpy as np
import pytest
from test_tui_support import synthetic_skill

from clasp_tui.adapters import compat_from_kmps, compat_from_skill
from clasp_tui.plots import fused_specs, marker_letters, path_specs, std_specs
from clasp_tui.widgets.braille import Band, Marker, PlotSpec, Series, render_plot


def _dots(text) -> np.ndarray:
    """Braille dot bits of each plot cell (rows x cols), axis gutter and labels removed."""
    rows = text.plain.split("\n")[:-1]
    return np.array([[ord(c) - 0x2800 if 0x2800 <= ord(c) <= 0x28FF else -1
                      for c in r[r.index("│") + 1:]] for r in rows])


def test_line_plot_puts_dots_where_the_data_is():
    spec = PlotSpec([Series(np.array([0.0, 1.0]), np.array([0.0, 1.0]))],
                    xlim=(0.0, 1.0), ylim=(0.0, 1.0))
    text = render_plot(spec, width=22, height=11)  # gutter "1│": 20 x 10 cells, 40 x 40 dots
    cells = _dots(text)
    assert cells.shape == (10, 20)
    # a diagonal from bottom left to top right: bottom-left and top-right cells lit, others not
    assert cells[-1, 0] > 0 and cells[0, -1] > 0
    assert cells[0, 0] == 0 and cells[-1, -1] == 0
    # one lit cell per column pair on the diagonal, connected (no empty column)
    assert all((cells[:, c] > 0).any() for c in range(20))
    assert text.plain.split("\n")[0].strip().startswith("1")  # y max label on the top row


def test_bands_shade_columns_and_markers_replace_dots():
    spec = PlotSpec([Series(np.linspace(0, 1, 5), np.zeros(5))], bands=[Band(0.0, 0.5, "red")],
                    markers=[Marker(1.0, 0.0, "Q")], xlim=(0.0, 1.0), ylim=(-1.0, 1.0))
    text = render_plot(spec, width=27, height=6)
    row = text.plain.split("\n")[2]
    assert "Q" in row and row.rstrip().endswith("Q")
    shaded = sum(s.end - s.start for s in text.spans if "red" in str(s.style))
    assert shaded == 5 * 12  # gutter "-1│": 24 columns, the first 12 shaded on all 5 rows


def test_equal_aspect_keeps_a_square_square():
    sq = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0, 0]], float)
    spec = PlotSpec([Series(sq[:, 0], sq[:, 1])], xlim=(0, 1), ylim=(0, 1), equal=True)
    cells = _dots(render_plot(spec, width=47, height=11))  # 40 x 10 cells = 80 x 40 dots
    cols = np.flatnonzero((cells > 0).any(axis=0))
    rows = np.flatnonzero((cells > 0).any(axis=1))
    width_dots, height_dots = 2 * (cols[-1] - cols[0] + 1), 4 * (rows[-1] - rows[0] + 1)
    assert abs(width_dots - height_dots) <= 4


def test_marker_letters_are_unique():
    letters = marker_letters(["plate", "potted_meat_can", "apple", "pear"])
    assert letters["plate"] == "P" and letters["apple"] == "A"
    assert len(set(letters.values())) == 4


def test_path_specs_show_objects_tcp_and_path():
    objects = [{"label": "apple", "position": [0.5, -0.2, 0.04]},
               {"label": "plate", "position": [0.5, 0.2, 0.01]}]
    path = np.column_stack([np.linspace(0.3, 0.5, 20), np.zeros(20), np.linspace(0.4, 0.1, 20)])
    top, side = path_specs(objects, path, tcp=path[-1], target=path[-1] + 0.01)
    assert [m.char for m in top.markers] == ["A", "P", "+", "@"]
    assert top.markers[1].y == pytest.approx(0.2) and side.markers[1].y == pytest.approx(0.01)
    text = render_plot(top, 60, 14).plain
    assert "A" in text and "P" in text and "@" in text


def test_std_and_fused_specs_of_a_skill():
    skill = synthetic_skill()
    data = compat_from_skill(skill)
    specs = std_specs(data)
    assert len(specs) == 6 and specs[0].title.startswith("std x")
    assert data.std_a.shape == (200, 6)
    # the object frame is the certain one while grasping, the target frame while placing
    assert data.owner[int(0.45 * 199)] == "a" and data.owner[int(0.95 * 199)] == "b"
    fused = fused_specs(data)
    assert len(fused) == 3 and data.fused.shape == (120, 3)
    # the fused mean follows the more certain local mean: near the object at grasp time
    g = int(0.45 * 119)
    mean_a, mean_b = data.local_means.values()
    assert np.linalg.norm(data.fused[g] - mean_a[g]) < 0.5 * np.linalg.norm(mean_a[g] - mean_b[g])


def test_compat_from_kmps_matches_the_core_report():
    skill = synthetic_skill()
    a, b = skill.model.local("object"), skill.model.local("target")
    data = compat_from_kmps(a, b, ("s.object", "s.target"), tau=0.01)
    assert data.labels == ("s.object", "s.target")
    assert data.tau == 0.01
    assert data.regions[0][0] == 0.0 and data.regions[-1][1] == 1.0
    same = compat_from_kmps(a, a)
    assert not same.compatible and set(same.owner) == {"none"}

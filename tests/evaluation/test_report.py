"""The visual report: overlays per scene and an index sorted worst first."""

from __future__ import annotations

import numpy as np
from PIL import Image

from frinet_cli.evaluation.report import GT_COLOUR, PRED_FP, write_report
from frinet_cli.evaluation.runner import evaluate_predictions

ROOM_1 = [[20, 20], [120, 20], [120, 200], [20, 200]]
ROOM_2 = [[126, 20], [230, 20], [230, 200], [126, 200]]
JUNK = [[150, 210], [250, 210], [250, 250], [150, 250]]


def test_report_overlays_and_worst_first_index(tmp_path, coco_dataset, predictions_folder):
    data = coco_dataset(tmp_path / "data", {1: [ROOM_1, ROOM_2], 2: [ROOM_1], 3: [ROOM_2]})
    moved = [[20, 20], [120, 20], [128, 200], [20, 200]]
    preds = predictions_folder(tmp_path / "preds", {1: [ROOM_1, ROOM_2], 2: [moved, JUNK]})
    result = evaluate_predictions("synthetic", data, preds)
    index = write_report(result, tmp_path / "report" / "nested")
    page = index.read_text()
    # 3 has no prediction (worst), 2 is imperfect, 1 is perfect
    assert page.index("<td>00003</td>") < page.index("<td>00002</td>") < page.index("<td>00001</td>")
    assert "no prediction file" in page and "all scenes" in page
    assert "<td>predictions: 1 outside</td>" in page  # scene 2: the junk room beyond the building
    assert "<b>rooms not matched</b>: predictions: 1 outside" in page  # over the scored scenes (3 has no prediction)
    overlay = np.asarray(Image.open(index.parent / "scene_00002.png"))
    assert overlay.shape == (512, 512, 3)
    colours = {tuple(c) for c in overlay.reshape(-1, 3)}
    assert GT_COLOUR in colours and PRED_FP in colours  # the unmatched prediction is drawn in red
    assert sorted(p.name for p in index.parent.glob("*.png")) == [f"scene_0000{i}.png" for i in (1, 2, 3)]
    assert not list(index.parent.glob(".*tmp*"))  # atomic writes leave no temporary files

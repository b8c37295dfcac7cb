"""``poise batch`` on a JSON-lines file: a bad line's error points into that line (round 14 audit).

Each line was handed to the JSON parser with its line terminator, so a truncated line's error read
``st.jsonl:2: not valid JSON: Expecting ',' delimiter at line 2, column 1``: a line 2 that the
file's line 2 does not have. Without the terminator it points at the column where the line ends.
"""

import json

import poise.cli


def test_truncated_jsonl_line_error_points_into_the_line(tmp_path, capsys):
    good = {"contacts": [{"position": [0, 0, 0], "normal": [0, 0, 1], "mu": 0.5},
                         {"position": [1, 0, 0], "normal": [0, 0, 1], "mu": 0.5},
                         {"position": [0, 1, 0], "normal": [0, 0, 1], "mu": 0.5}]}
    bad = '{"contacts": [1, 2'  # cut off after column 18
    src = tmp_path / "st.jsonl"
    src.write_text(json.dumps(good) + "\n" + bad + "\r\n" + json.dumps(good) + "\n")
    out = tmp_path / "out.jsonl"
    assert poise.cli.main(["batch", str(src), "--out", str(out)]) == 0
    rows = [json.loads(line) for line in out.read_text().splitlines()]
    assert [r["index"] for r in rows] == [0, 1, 2]  # no row lost or repeated
    assert [r["status"] for r in rows] == ["bounded", "error", "bounded"]
    err = rows[1]["error"]
    assert "st.jsonl:2: not valid JSON" in err
    assert f"at line 1, column {len(bad) + 1}" in err, err

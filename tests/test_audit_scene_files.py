"""Audit (round 2): scene files and JSON lines that editors and scripts really produce."""

import json

import numpy as np
import pytest

import poise
from poise.cli import main

SCENE = {"name": "t", "mu": 0.5, "contacts": [{"position": [0, 0, 0], "normal": [0, 0, 1]},
                                              {"position": [1, 0, 0], "normal": [0, 0, 1]},
                                              {"position": [0, 1, 0], "normal": [0, 0, 1]}]}


@pytest.mark.parametrize("suffix", [".json", ".yaml"])
def test_a_scene_saved_with_a_byte_order_mark_reads_as_without(tmp_path, suffix):
    # Windows editors save UTF-8 with a BOM; json refused it ("Unexpected UTF-8 BOM")
    plain, marked = tmp_path / f"a{suffix}", tmp_path / f"b{suffix}"
    plain.write_text(json.dumps(SCENE), encoding="utf-8")
    marked.write_text(json.dumps(SCENE), encoding="utf-8-sig")
    assert marked.read_bytes().startswith(b"\xef\xbb\xbf")
    a, b = poise.load_scene(plain), poise.load_scene(marked)
    assert np.array_equal(a.points, b.points) and np.array_equal(a.mu, b.mu) and a.name == b.name


@pytest.mark.parametrize("suffix, text", [(".json", "[" * 100_000 + "]" * 100_000),
                                          (".yaml", "[" * 100_000 + "]" * 100_000)])
def test_a_scene_nested_beyond_the_parsers_depth_is_an_input_error(tmp_path, suffix, text):
    # a RecursionError from the parser came out as the CLI's "internal error"
    p = tmp_path / f"deep{suffix}"
    p.write_text(text)
    with pytest.raises(poise.InputError, match="deep"):
        poise.load_scene(p)


def test_a_json_lines_file_with_a_byte_order_mark_gives_the_same_first_row(tmp_path, capsys):
    line = json.dumps(SCENE)
    plain, marked = tmp_path / "a.jsonl", tmp_path / "b.jsonl"
    plain.write_text(line + "\n" + line + "\n", encoding="utf-8")
    marked.write_text(line + "\n" + line + "\n", encoding="utf-8-sig")
    rows = []
    for src in (plain, marked):
        out = tmp_path / (src.stem + "-out.jsonl")
        assert main(["batch", str(src), "--out", str(out)]) == 0
        rows.append([json.loads(r) for r in out.read_text().splitlines()])
    assert [r["status"] for r in rows[1]] == ["bounded", "bounded"]
    assert rows[0][0]["inner"] == rows[1][0]["inner"]


@pytest.mark.parametrize("suffix", [".json", ".yaml"])
def test_a_batch_row_of_a_scene_nested_too_deep_is_an_input_error_naming_the_file(tmp_path, suffix):
    # batch read scene files with its own copy of the parsing, which let the parser's RecursionError
    # through as the row's error; a batch row now says what load_scene says
    folder = tmp_path / "scenes"
    folder.mkdir()
    (folder / "a.json").write_text(json.dumps(SCENE), encoding="utf-8")
    (folder / f"deep{suffix}").write_text("[" * 100_000 + "]" * 100_000)
    out = tmp_path / "out.jsonl"
    assert main(["batch", str(folder), "--out", str(out)]) == 0
    rows = {r["source"].rsplit("/", 1)[-1]: r for r in map(json.loads, out.read_text().splitlines())}
    assert rows["a.json"]["status"] == "bounded"
    bad = rows[f"deep{suffix}"]
    assert bad["status"] == "error" and bad["error"].startswith("InputError") and "nested too deep" in bad["error"]
    assert f"deep{suffix}" in bad["error"]
    with pytest.raises(poise.InputError) as direct:
        poise.load_scene(folder / f"deep{suffix}")
    assert bad["error"] == f"InputError: {direct.value}"

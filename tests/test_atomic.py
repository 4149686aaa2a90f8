"""pushjax.atomic: atomic writes, and JSON files that may be gzip-compressed."""
import gzip
import json

import pytest

from pushjax.atomic import atomic_write_json, read_json

OBJ = {"objects": {"block": {"success_rate": 0.95, "per_episode": [{"success": True, "steps": 41}] * 50}}}


def test_a_gz_path_is_written_gzip_compressed_and_reads_back(tmp_path):
    path = tmp_path / "r.json.gz"
    atomic_write_json(path, OBJ)
    raw = path.read_bytes()
    assert raw[:2] == b"\x1f\x8b"
    assert json.loads(gzip.decompress(raw)) == OBJ
    assert read_json(path) == OBJ


def test_a_plain_path_is_written_as_plain_json(tmp_path):
    path = tmp_path / "r.json"
    atomic_write_json(path, OBJ)
    assert json.loads(path.read_text()) == OBJ
    assert read_json(path) == OBJ


def test_the_same_object_gives_the_same_gzip_bytes(tmp_path, monkeypatch):
    """No time in the gzip header: re-running a report later does not change its bytes."""
    import time

    a, b = tmp_path / "a.json.gz", tmp_path / "b.json.gz"
    atomic_write_json(a, OBJ)
    monkeypatch.setattr(time, "time", lambda: 2_000_000_000.0)  # what gzip stamps by default
    atomic_write_json(b, OBJ)
    assert a.read_bytes() == b.read_bytes()
    assert a.read_bytes()[4:8] == bytes(4)  # MTIME field zero


def test_an_upper_case_gz_suffix_is_compressed_too(tmp_path):
    path = tmp_path / "R.JSON.GZ"
    atomic_write_json(path, OBJ)
    assert path.read_bytes()[:2] == b"\x1f\x8b"


def test_read_json_tells_gzip_by_its_content_not_its_name(tmp_path):
    path = tmp_path / "misnamed.json"
    path.write_bytes(gzip.compress(json.dumps(OBJ).encode()))
    assert read_json(path) == OBJ


@pytest.mark.parametrize("damage, error", [("truncated", EOFError), ("corrupt", OSError)])
def test_a_damaged_gzip_file_raises_the_documented_error(tmp_path, damage, error):
    raw = gzip.compress(json.dumps(OBJ).encode() * 20)
    bad = raw[: len(raw) // 2] if damage == "truncated" else raw[:12] + bytes(64) + raw[76:]
    path = tmp_path / "r.json.gz"
    path.write_bytes(bad)
    with pytest.raises(error):
        read_json(path)


def test_text_that_is_not_json_raises_value_error(tmp_path):
    path = tmp_path / "r.json"
    path.write_text("not json")
    with pytest.raises(ValueError):
        read_json(path)

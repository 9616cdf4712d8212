"""The one reader of users' files (hcvt_mj.paper.files): what it accepts and each refusal."""

from __future__ import annotations

import os

import pytest

from hcvt_mj.paper.files import read_text


class Refused(ValueError):
    pass


def _read(path, limit=2048):
    return read_text(path, what="test file", limit=limit, error=Refused, missing=" (a hint)")


def test_a_file_of_exactly_the_limit_is_read_one_byte_more_is_refused(tmp_path):
    path = tmp_path / "f.txt"
    path.write_bytes(b"x" * 2048)
    assert _read(path) == "x" * 2048
    path.write_bytes(b"x" * 2049)
    with pytest.raises(Refused, match=r"f\.txt: larger than 2 KiB; not a test file"):
        _read(path)


def test_the_limit_is_said_in_the_unit_people_write_it():
    from hcvt_mj.paper.files import _size
    assert (_size(4 << 20), _size(1 << 20), _size(64 << 10), _size(3 << 19)) == (
        "4 MiB", "1 MiB", "64 KiB", "1536 KiB")


def test_a_byte_order_mark_is_dropped_and_other_text_kept(tmp_path):
    path = tmp_path / "f.txt"
    path.write_bytes(b"\xef\xbb\xbft,v\n\xc3\xa9")
    assert _read(path) == "t,v\né"


@pytest.mark.parametrize("make, words", [
    (lambda p: None, "no such test file (a hint)"),
    (lambda p: p.mkdir(), "cannot read the test file: not a regular file"),
    (lambda p: os.mkfifo(p), "cannot read the test file: not a regular file"),   # open() would block
    (lambda p: p.write_bytes(b"ok\xff"), "not UTF-8 text (byte 2)"),
])
def test_each_refusal_is_one_line_naming_the_file_in_the_callers_error(tmp_path, make, words):
    path = tmp_path / "f.txt"
    make(path)
    with pytest.raises(Refused) as e:
        _read(path)
    assert str(e.value).startswith(f"{path}: {words}")
    assert "\n" not in str(e.value)


def test_a_device_is_refused_before_it_is_read():
    with pytest.raises(Refused, match="/dev/zero: cannot read the test file: not a regular file"):
        _read("/dev/zero", limit=1 << 30)

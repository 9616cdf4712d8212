"""Loading other vehicles from TOML: every bad input gives one clear error naming file and field."""

from __future__ import annotations

import json
import math
import re
import tomllib
from pathlib import Path

import pytest

from hcvt_mj.paper.params import RANGER_TOML, DesignFileError, load_design, ranger


def _ranger_raw() -> dict:
    with RANGER_TOML.open("rb") as f:
        return tomllib.load(f)


def _value(v) -> str:
    """One TOML value (the test's own writer, so that the loader is not used to make its input)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v == math.inf else
                                            "-inf" if v == -math.inf else repr(v))
    if isinstance(v, int):
        return str(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    raise TypeError(v)


def _write(path: Path, raw: dict) -> Path:
    lines = [f"{k} = {_value(v)}" for k, v in raw.items() if not isinstance(v, dict)]
    for section, table in raw.items():
        if isinstance(table, dict):
            lines.append(f"\n[{section}]")
            lines += [f"{k} = {_value(v)}" for k, v in table.items()]
    path.write_text("\n".join(lines) + "\n")
    return path


# Every numeric field of the Ranger's file, as (section, field), read from the file itself.
FIELDS = [(s, f) for s, t in _ranger_raw().items() if isinstance(t, dict)
          for f, v in t.items() if not isinstance(v, (list, str))]
# ... and every string field of a section ([engine] name and bsfc_map)
STRING_FIELDS = [(s, f) for s, t in _ranger_raw().items() if isinstance(t, dict)
                 for f, v in t.items() if isinstance(v, str)]
# optional numeric fields: (section, field) -> the attribute that is None without them
OPTIONAL = {("engine", "cold_bag1_fuel_increase_pct"): "cold_bag1_fuel_increase"}
BAD_VALUES = {
    "non-numeric": ("3.55", "must be a number"),
    "boolean": (True, "must be a number"),
    "infinite": (math.inf, "must be finite"),
    "minus-infinite": (-math.inf, "must be finite"),
    "nan": (math.nan, "must be finite"),
    "zero": (0.0, "must be positive"),
    "integer-zero": (0, "must be positive"),
    "negative": (-1.0, "must be positive"),
}


def test_the_test_writer_reproduces_the_ranger(tmp_path):
    assert load_design(_write(tmp_path / "copy.toml", _ranger_raw())) == ranger()


@pytest.mark.parametrize("section,field", FIELDS + STRING_FIELDS)
def test_missing_field_is_named(tmp_path, section, field):
    raw = _ranger_raw()
    del raw[section][field]
    path = _write(tmp_path / "v.toml", raw)
    if (section, field) in OPTIONAL:
        assert getattr(getattr(load_design(path), section), OPTIONAL[section, field]) is None
        return
    with pytest.raises(DesignFileError) as e:
        load_design(path)
    assert str(path) in str(e.value) and f"missing field '{section}.{field}'" in str(e.value)


@pytest.mark.parametrize("section", [s for s, t in _ranger_raw().items() if isinstance(t, dict)])
def test_unknown_field_is_named(tmp_path, section):
    raw = _ranger_raw()
    raw[section]["typo_field"] = 1.0
    path = _write(tmp_path / "v.toml", raw)
    with pytest.raises(DesignFileError) as e:
        load_design(path)
    assert str(path) in str(e.value) and f"unknown field '{section}.typo_field'" in str(e.value)


@pytest.mark.parametrize("kind", sorted(BAD_VALUES))
@pytest.mark.parametrize("section,field", FIELDS)
def test_bad_value_is_named(tmp_path, section, field, kind):
    value, message = BAD_VALUES[kind]
    raw = _ranger_raw()
    raw[section][field] = value
    path = _write(tmp_path / "v.toml", raw)
    with pytest.raises(DesignFileError) as e:
        load_design(path)
    assert str(path) in str(e.value) and f"field '{section}.{field}' {message}" in str(e.value)


@pytest.mark.parametrize("kind", sorted(BAD_VALUES))
def test_bad_gear_ratio_is_named(tmp_path, kind):
    value, message = BAD_VALUES[kind]
    raw = _ranger_raw()
    raw["gearbox"]["ratios"][2] = value
    path = _write(tmp_path / "v.toml", raw)
    with pytest.raises(DesignFileError) as e:
        load_design(path)
    assert str(path) in str(e.value) and f"field 'gearbox.ratios[2]' {message}" in str(e.value)


@pytest.mark.parametrize("ratios", [[], 3.72, "3.72"])
def test_gearbox_must_be_a_non_empty_list(tmp_path, ratios):
    raw = _ranger_raw()
    raw["gearbox"]["ratios"] = ratios
    path = _write(tmp_path / "v.toml", raw)
    with pytest.raises(DesignFileError, match=r"field 'gearbox.ratios' must be a non-empty list"):
        load_design(path)


@pytest.mark.parametrize("section", ["vehicle", "gearbox", "differential", "pitch_radii_mm",
                                     "centre_distances_mm", "hydrostat", "nominal"])
def test_missing_section_is_named(tmp_path, section):
    raw = _ranger_raw()
    del raw[section]
    path = _write(tmp_path / "v.toml", raw)
    with pytest.raises(DesignFileError, match=rf"{re.escape(str(tmp_path))}.*missing section \[{section}\]"):
        load_design(path)


@pytest.mark.parametrize("section", ["vehicle", "gearbox", "paper_ratio_table"])
def test_section_given_as_a_value_is_named(tmp_path, section):
    raw = _ranger_raw()
    raw[section] = 1.0
    path = _write(tmp_path / "v.toml", raw)
    with pytest.raises(DesignFileError, match=rf"field '{section}' must be a section"):
        load_design(path)


def test_unknown_top_level_field_is_named(tmp_path):
    raw = _ranger_raw()
    raw["colour"] = "red"
    path = _write(tmp_path / "v.toml", raw)
    with pytest.raises(DesignFileError, match=rf"{re.escape(str(tmp_path))}.*unknown field 'colour'"):
        load_design(path)


def test_name_must_be_a_string(tmp_path):
    raw = _ranger_raw()
    raw["name"] = 7
    with pytest.raises(DesignFileError, match="field 'name' must be a string"):
        load_design(_write(tmp_path / "v.toml", raw))


def test_file_that_is_not_toml_is_a_clear_error(tmp_path):
    path = tmp_path / "v.toml"
    path.write_text("[vehicle\nmass_kg = 1\n")
    with pytest.raises(DesignFileError, match=rf"{re.escape(str(path))}: not valid TOML"):
        load_design(path)


def test_file_that_is_not_utf8_is_a_clear_error(tmp_path):
    path = tmp_path / "v.toml"
    path.write_bytes(b'name = "\xff"\n')
    with pytest.raises(DesignFileError, match=rf"{re.escape(str(path))}: not UTF-8 text \(byte 8\)"):
        load_design(path)


def test_missing_file_is_a_clear_error(tmp_path):
    with pytest.raises(DesignFileError, match=rf"{re.escape(str(tmp_path / 'none.toml'))}: no such vehicle file"):
        load_design(tmp_path / "none.toml")


def test_directory_is_a_clear_error(tmp_path):
    with pytest.raises(DesignFileError, match=rf"{re.escape(str(tmp_path))}: cannot read"):
        load_design(tmp_path)


def test_paper_ratio_table_is_optional(tmp_path):
    raw = _ranger_raw()
    del raw["paper_ratio_table"]
    design = load_design(_write(tmp_path / "v.toml", raw))
    assert design.ratios("as_built") == ranger().ratios("as_built")
    with pytest.raises(ValueError, match=r"has no \[paper_ratio_table\]"):
        design.ratios("paper_table")
    # The idealised set is then built from the as-built one; these radii round to the same set.
    assert design.ratios("idealised") == ranger().ratios("idealised")


def test_design_whose_ratios_cannot_be_idealised_is_a_clear_error(tmp_path):
    raw = _ranger_raw()
    del raw["paper_ratio_table"]
    raw["pitch_radii_mm"]["rh"] = 0.1   # nh = 0.1 / 64.44 rounds to 0.00
    design = load_design(_write(tmp_path / "v.toml", raw))
    with pytest.raises(ValueError, match="no idealised ratio set"):
        design.ratios("idealised")


@pytest.mark.parametrize("section,field", STRING_FIELDS)
@pytest.mark.parametrize("value", [1.0, "", True])
def test_a_string_field_that_is_not_a_string_is_named(tmp_path, section, field, value):
    raw = _ranger_raw()
    raw[section][field] = value
    path = _write(tmp_path / "v.toml", raw)
    with pytest.raises(DesignFileError, match=f"'{section}.{field}' must be a non-empty string"):
        load_design(path)

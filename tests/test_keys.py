"""A case key is declared once (reduced_model.keys): the validation, the defaults, the keys
table of ``reduced-model keys`` and the documentation's table are all made from it."""

import re

import pytest

from reduced_model import keys
from reduced_model.io.case import CaseError, key_table, load_case
from reduced_model.cli import main
from reduced_model.keys import Key, number
from verification.docs_pages import keys_markdown

#: A key no model reads: what one declaration gives it everywhere.
NEW_KEY = Key("drive.onset_s", 0.1, "time before the drive starts", number(0, 10), "s",
              "a key declared by this test")


@pytest.fixture
def declared(monkeypatch):
    monkeypatch.setattr(keys, "KEYS", keys.KEYS + (NEW_KEY,))


def test_a_new_key_is_validated_defaulted_listed_and_documented(declared, tmp_path, capsys):
    assert load_case(raw={}).get("drive.onset_s") == 0.1
    assert load_case(raw={"drive": {"onset_s": 2.5}}).get("drive.onset_s") == 2.5
    bad = tmp_path / "bad.yaml"
    bad.write_text("drive:\n  onset_s: 20\n")
    with pytest.raises(CaseError, match=re.escape(
            f"{bad}: key 'drive.onset_s': 20 is not allowed; allowed: a number in [0, 10]")):
        load_case(bad)
    assert main(["run", str(bad), "--out", str(tmp_path / "out")]) == 2
    assert "drive.onset_s" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()

    row = {r["key"]: r for r in key_table()}["drive.onset_s"]
    assert (row["default"], row["allowed"], row["unit"]) == (0.1, "a number in [0, 10]", "s")
    assert main(["keys", "drive"]) == 0
    assert re.search(r"drive\.onset_s\s+default 0\.1; a number in \[0, 10\]",
                     capsys.readouterr().out)
    assert re.search(r"\| `drive\.onset_s` \| `0\.1` \| a number in \[0, 10\] \| time before "
                     r"the drive starts \(s\); a key declared by this test \|", keys_markdown())


def test_without_the_declaration_the_key_is_unknown():
    with pytest.raises(CaseError, match="unknown key|Additional properties"):
        load_case(raw={"drive": {"onset_s": 0.1}})


def test_every_declared_default_is_allowed_by_its_own_declaration():
    """A declaration that contradicts itself would refuse a case that leaves the key out."""
    import jsonschema

    made = keys.schema()
    jsonschema.Draft202012Validator(made).validate(keys.defaults())
    ring = {**keys.defaults(), "ring": keys.section_defaults("ring")}
    jsonschema.Draft202012Validator(made).validate(ring)
    assert [k.name for k in keys.KEYS] == [r["key"] for r in key_table()]
    assert len({k.name for k in keys.KEYS}) == len(keys.KEYS)

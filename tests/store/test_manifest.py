from pathlib import Path

from demoflow.store.manifest import artefact_id, list_files, sha256_file


def test_id_is_deterministic_and_sensitive_to_every_input():
    base = artefact_id("collect", "1", {"episodes": 20, "seed": 0}, {"expert": ["abc"]})
    assert base == artefact_id("collect", "1", {"seed": 0, "episodes": 20}, {"expert": ["abc"]})
    assert len(base) == 16 and int(base, 16) >= 0
    variants = [
        artefact_id("clean", "1", {"episodes": 20, "seed": 0}, {"expert": ["abc"]}),
        artefact_id("collect", "2", {"episodes": 20, "seed": 0}, {"expert": ["abc"]}),
        artefact_id("collect", "1", {"episodes": 21, "seed": 0}, {"expert": ["abc"]}),
        artefact_id("collect", "1", {"episodes": 20, "seed": 0}, {"expert": ["abd"]}),
        artefact_id("collect", "1", {"episodes": 20, "seed": 0}, {}),
    ]
    assert len({base, *variants}) == 6


def test_list_files_hashes_everything_but_the_manifest(tmp_path: Path):
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "a.bin").write_bytes(b"abc")
    (tmp_path / "manifest.json").write_text("{}")
    entries = list_files(tmp_path)
    assert [e.path for e in entries] == ["sub/a.bin"]
    assert entries[0].size == 3
    assert entries[0].sha256 == "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
    assert sha256_file(tmp_path / "sub" / "a.bin") == entries[0].sha256


def test_a_parameter_added_later_keeps_old_ids_while_unset():
    from pydantic import Field

    from demoflow.stages.base import ADDED_LATER, StageParams

    class Before(StageParams):
        episodes: int = 20

    class After(StageParams):
        episodes: int = 20
        checkpoint: str | None = Field(None, json_schema_extra=ADDED_LATER)

    assert After().model_dump(mode="json") == Before().model_dump(mode="json") == {"episodes": 20}
    assert After(checkpoint="10%").model_dump(mode="json") == {"episodes": 20, "checkpoint": "10%"}
    ids = {artefact_id("collect", "1", m.model_dump(mode="json"), {}) for m in (Before(), After())}
    assert len(ids) == 1

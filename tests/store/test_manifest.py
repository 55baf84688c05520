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

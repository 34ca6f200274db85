"""Unusable output targets are refused before any work, in one line."""

import pytest

from seat_env.atomic import check_target
from seat_env.cli import main
from seat_env.errors import InputError


def test_check_target(tmp_path):
    f = tmp_path / "file.txt"
    f.write_text("x")
    assert check_target(tmp_path / "new" / "deeper" / "o.json", "--json") == tmp_path / "new" / "deeper" / "o.json"
    assert not (tmp_path / "new").exists()  # the probe writes nothing that stays
    assert list(tmp_path.iterdir()) == [f]
    with pytest.raises(InputError, match="names a folder"):
        check_target(tmp_path, "--json")
    with pytest.raises(InputError, match="exists and is not a folder"):
        check_target(f, "--out", folder=True)
    with pytest.raises(InputError, match="is not a folder"):
        check_target(f / "sub" / "o.json", "--json")
    assert check_target(None, "--json") is None


def test_unwritable_folder_is_refused(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        try:
            (ro / "probe").write_text("x")
            pytest.skip("this user can write into read-only folders (root)")
        except OSError:
            pass
        with pytest.raises(InputError, match="cannot write in"):
            check_target(ro / "o.json", "--json")
    finally:
        ro.chmod(0o700)


@pytest.mark.parametrize("argv", [
    ["simulate", "--load", "55", "--controller", "skyhook", "--rms", "1", "--duration", "5", "--seed", "1",
     "--out", "{f}/sub"],
    ["benchmark", "paper", "--json", "{f}/o.json"],
    ["diagnose", "{d}", "--report", "{f}/r"],
])
def test_cli_refuses_before_work(tmp_path, capsys, argv):
    f = tmp_path / "file.txt"
    f.write_text("x")
    code = main([a.format(f=f, d=tmp_path) for a in argv])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "is not a folder" in err[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file.txt"]

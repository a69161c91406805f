"""``blockrc paper``'s options: workers, the two paths."""

from blockrc.cli.main import main


def test_blockrc_paper_option_errors(capsys):
    assert main(["paper", "--workers", "-1"]) == 2
    assert "--workers must be 0 or more" in capsys.readouterr().err
    assert main(["paper", "--batch-size", "0"]) == 2
    assert "--batch-size must be at least 1" in capsys.readouterr().err
    assert main(["paper", "--reference", "--compare"]) == 2
    assert "not allowed with argument" in capsys.readouterr().err

"""Command-line polish: built-in case files, one speed syntax, mode numbers from 1, plain warnings."""

import json

import numpy as np
import pytest

from aeroelastic.casefiles.loader import builtin_cases, load_case
from aeroelastic.cli import main


def test_cases_sorted_and_shown(capsys, tmp_path):
    assert main(["cases"]) == 0
    names = [line.split()[0] for line in capsys.readouterr().out.splitlines()]
    assert names == sorted(names) and names.index("conner-3dof") < names.index("conner-3dof-freeplay")
    assert main(["cases", "--show", "goland"]) == 0
    text = capsys.readouterr().out
    # the text printed is the case: written to a file it loads as the built-in one
    path = tmp_path / "mine.toml"
    path.write_text(text)
    assert load_case(path).tables == load_case("goland").tables
    assert main(["cases", "--show", "no-such-case"]) == 2
    assert "unknown built-in case 'no-such-case'" in capsys.readouterr().err
    assert len(names) == len(builtin_cases())


def test_flutter_speeds_lo_hi_and_mode_numbers_from_one(capsys):
    assert main(["flutter", "fung-bridge", "--speeds", "100:200", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert len(out["modes"][0]["speeds"]) == 50          # LO:HI: the default 50 speeds
    # Fung's bridge flutters in its pitch branch, the second of the two modes (161.76 ft/s)
    assert out["critical_mode"] == 2 and out["critical_mode_label"].startswith("mode 2")
    assert [c["mode"] for c in out["crossings"] if c["kind"] == "flutter"][0] == 2
    assert out["flutter_speed"] == pytest.approx(161.76, rel=1e-4)
    assert main(["flutter", "fung-bridge", "--speeds", "100:200"]) == 0
    assert "(mode 2" in capsys.readouterr().out
    assert main(["flutter", "fung-bridge", "--speeds", "100:fast"]) == 2
    assert "--speeds must be LO:HI or LO:HI:N" in capsys.readouterr().err


def test_continue_takes_lo_hi_n(capsys):
    assert main(["continue", "fung-bridge-freeplay", "--speeds", "120:220:21", "--points", "4", "--marched", "0",
                 "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    # the Hopf point of the 21-speed sweep is the linear flutter speed of the one-pole model
    linear = main(["flutter", "fung-bridge-freeplay", "--method", "statespace", "--speeds", "120:220:21", "--json"])
    assert linear == 0
    flutter = json.loads(capsys.readouterr().out)["flutter_speed"]
    assert out["hopf"]["speed"] == pytest.approx(flutter, rel=1e-6)


def test_a_warning_is_one_plain_line():
    import subprocess
    import sys

    # a command that warns, in a process of its own: pytest records warnings instead of showing them
    script = ("import warnings\n"
              "from aeroelastic import cli\n"
              "from aeroelastic.flutter.tracking import ModeSwapWarning\n"
              "def warns(args):\n"
              "    warnings.warn('mode tracking is ambiguous between 191.3 and 191.4', ModeSwapWarning)\n"
              "    return 0\n"
              "cli.cmd_cases = warns\n"
              "raise SystemExit(cli.main(['cases']))\n")
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0
    assert done.stderr == "aeroelastic: warning: mode tracking is ambiguous between 191.3 and 191.4\n"


def test_flutter_plot_options(tmp_path, capsys):
    plot = tmp_path / "vg.png"
    assert main(["flutter", "goland", "--method", "k", "--plot", str(plot), "--modes", "1,2",
                 "--speed-range", "50:250"]) == 0
    assert plot.is_file()
    assert main(["flutter", "goland", "--plot", str(plot), "--modes", "9"]) == 2
    assert "--modes [9]: the result has modes 1 to 4" in capsys.readouterr().err


def test_modes_reads_no_aerodynamics():
    from aeroelastic.structures.modes import case_modes, structure_only

    case = load_case("goland-dlm", edit=structure_only)
    assert "gaf" not in case.extras
    # the structure is the same: its natural frequencies equal those of the full case's strip twin. Both
    # files give the same beam data to the same component, so the same matrices meet the same eigensolver
    # in one process: the same operations on the same numbers, exact
    np.testing.assert_array_equal(case_modes(case).frequencies_hz, case_modes(load_case("goland")).frequencies_hz)

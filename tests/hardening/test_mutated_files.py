"""The reliability benchmark's mutated experiment files, a fixed seed and a small count: none
ends in a traceback, none hangs, none writes outside its output folder."""

from __future__ import annotations

from hardening_files import reliability_files


def test_sixty_mutated_files_give_no_traceback_hang_or_write_outside(tmp_path):
    result = reliability_files.malformed_experiment_files(60, seed=11, workdir=tmp_path, jobs=2, timeout_s=120)
    assert result["malformed_experiment_files"] == 60
    assert (result["tracebacks"], result["hangs"], result["writes_outside_out"], result["crashes"]) == (0, 0, 0, 0), \
        result["failures"]
    assert result["multi_line_errors"] == 0, result["examples"]
    codes = result["exit_codes"]
    assert codes.get("2", 0) > 30 and codes.get("0", 0) > 0  # most refused at load, some still valid and run
    assert set(codes) <= {"0", "2"}


def test_the_same_seed_gives_the_same_files():
    bases = reliability_files.load_bases()
    import random

    first = [reliability_files.mutant(bases, random.Random(5)).content for _ in range(1)]
    again = [reliability_files.mutant(bases, random.Random(5)).content for _ in range(1)]
    assert first == again

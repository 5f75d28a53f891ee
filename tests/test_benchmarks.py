"""The benchmark results file keeps the latest rows of every benchmark."""

from benchmarks.__main__ import merge_rows

PREVIOUS = (
    "| benchmark | measured |\n|---|---|\n"
    "| (a) first | 1 |\n| (a) second | 2 |\n| (b) only | 3 |\n| (c) one | 4 |\n| (c) two | 5 |\n"
)


def test_merge_rows_keeps_every_row_of_benchmarks_not_run() -> None:
    body = merge_rows(PREVIOUS, {"(b)": ["| (b) only | 30 |\n"]})
    assert body == (
        "| (a) first | 1 |\n| (a) second | 2 |\n| (b) only | 30 |\n"
        "| (c) one | 4 |\n| (c) two | 5 |\n"
    )


def test_merge_rows_replaces_all_rows_of_a_benchmark_run_now() -> None:
    body = merge_rows(PREVIOUS, {"(a)": ["| (a) first | 10 |\n"]})
    assert body.splitlines()[:2] == ["| (a) first | 10 |", "| (b) only | 3 |"]
    assert "(a) second" not in body

"""Reading a measured table of a documentation page, for the tests that check it against the
stored results it was made from."""

from pathlib import Path


def table_rows(page: Path, header: str) -> list[str]:
    """The rows of the table of ``page`` whose header line is ``header`` (its alignment row skipped)."""
    lines = page.read_text().splitlines()
    start = lines.index(header) + 2
    rows = []
    for line in lines[start:]:
        if not line.startswith("|"):
            break
        rows.append(line)
    return rows


def shown_p(p: float) -> str:
    """A p-value as the pages show it: four decimals, or two significant digits below 0.0001."""
    return f"{p:.4f}" if p >= 1e-4 else f"{p:.1e}"

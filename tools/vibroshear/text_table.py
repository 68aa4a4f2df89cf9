"""Tables of strings: as Markdown, or for a terminal (columns right-aligned)."""

import sys


def md_table(header, rows):
    """A Markdown table: header, rule, one line per row of cells (strings)."""
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(out)


def print_table(head, lines, markdown=False, out=None):
    """head: the column names; lines: rows of cells (strings), one per row."""
    out = out or sys.stdout
    if markdown:
        print(md_table(head, lines), file=out)
        return
    widths = [max(len(c) for c in column) for column in zip(head, *lines)]
    for cells in [head] + list(lines):
        print("  ".join(c.rjust(w) for c, w in zip(cells, widths)), file=out)

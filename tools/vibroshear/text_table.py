"""A table of strings printed for a terminal (columns right-aligned) or as Markdown."""

import sys


def print_table(head, lines, markdown=False, out=None):
    """head: the column names; lines: rows of cells (strings), one per row."""
    out = out or sys.stdout
    if markdown:
        print("| " + " | ".join(head) + " |", file=out)
        print("|" + "---|" * len(head), file=out)
        for cells in lines:
            print("| " + " | ".join(cells) + " |", file=out)
        return
    widths = [max(len(c) for c in column) for column in zip(head, *lines)]
    for cells in [head] + list(lines):
        print("  ".join(c.rjust(w) for c, w in zip(cells, widths)), file=out)

"""Replaces the text between `<!-- rt-report: begin -->` and `<!-- rt-report: end -->` in a
Markdown file with a report (`make rt-report`), keeping everything else. Standard library only."""

import sys
from pathlib import Path

BEGIN, END = "<!-- rt-report: begin -->", "<!-- rt-report: end -->"


def main() -> None:
    doc_path, report_path = Path(sys.argv[1]), Path(sys.argv[2])
    doc = doc_path.read_text(encoding="utf-8")
    if BEGIN not in doc or END not in doc:
        sys.exit(f"splice: {doc_path} has no {BEGIN} ... {END} section")
    head, rest = doc.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    report = report_path.read_text(encoding="utf-8").strip()
    doc_path.write_text(f"{head}{BEGIN}\n{report}\n{END}{tail}", encoding="utf-8")
    print(f"splice: {report_path} written into {doc_path}")


if __name__ == "__main__":
    main()

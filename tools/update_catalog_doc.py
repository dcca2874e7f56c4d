#!/usr/bin/python3
"""Replaces the catalogue section of configs/README.md with `formation catalog` output (the
test FormationCli.CatalogIsDocumented checks they agree). Usage: tools/update_catalog_doc.py BIN"""
import pathlib
import subprocess
import sys

BEGIN = "<!-- formation catalog: begin (tools/update_catalog_doc.py) -->\n"
END = "<!-- formation catalog: end -->\n"
readme = pathlib.Path(__file__).resolve().parent.parent / "configs" / "README.md"
text = readme.read_text()
table = subprocess.run([sys.argv[1], "catalog"], check=True, capture_output=True, text=True).stdout
head, rest = text.split(BEGIN)
_, tail = rest.split(END)
readme.write_text(head + BEGIN + table + END + tail)

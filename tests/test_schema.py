#!/usr/bin/env python3
"""`formation schema` checked with a JSON Schema validator (Debian's python3-jsonschema).

Every shipped scenario (configs/, examples/) and every resolved scenario (`formation validate
--print`) must be valid; files the reader refuses for a key, a type or a range must be invalid.

usage: test_schema.py FORMATION_BIN SOURCE_DIR EXAMPLE_PLUGIN
"""
import copy
import json
import pathlib
import re
import subprocess
import sys
import unittest

import jsonschema
import yaml

BIN, SRC = sys.argv[1], pathlib.Path(sys.argv[2])
PLUGIN = str(pathlib.Path(sys.argv[3]).resolve())  # a relative --set path is relative to the file
del sys.argv[1:4]


class Yaml12Loader(yaml.SafeLoader):
    """PyYAML reads YAML 1.1, where 1e-3 (no dot) is a string; yaml-cpp and editors' YAML
    1.2 read it as a number, as the scenario reader does."""


Yaml12Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?$|^[-+]?\.(inf|Inf|INF)$|^\.(nan|NaN|NAN)$"),
    list("-+0123456789."))


def load(text):
    return yaml.load(text, Loader=Yaml12Loader)


def formation(*args):
    return subprocess.run([BIN, *args], check=True, capture_output=True, text=True).stdout


SCHEMA = json.loads(formation("schema", "--plugin", PLUGIN))
VALIDATOR = jsonschema.Draft202012Validator(SCHEMA)
WITH_PLUGIN = ["--set", f"plugins=[{PLUGIN}]"]


def scenarios():
    files = sorted((SRC / "configs").rglob("*.yaml")) + sorted((SRC / "examples").rglob("*.yaml"))
    assert len(files) > 30, files
    return files


def errors(doc):
    return [f"{'.'.join(map(str, e.absolute_path))}: {e.message[:200]}"
            for e in VALIDATOR.iter_errors(doc)]


class Schema(unittest.TestCase):
    def test_is_a_valid_draft_2020_12_schema(self):
        jsonschema.Draft202012Validator.check_schema(SCHEMA)
        self.assertIn("pd_reference", json.dumps(SCHEMA))  # the plugin's kinds are in it

    def test_every_shipped_scenario_is_valid(self):
        for f in scenarios():
            with self.subTest(file=str(f.relative_to(SRC))):
                self.assertEqual(errors(load(f.read_text())), [])

    def test_every_resolved_scenario_is_valid(self):
        for f in scenarios():
            with self.subTest(file=str(f.relative_to(SRC))):
                resolved = load(formation("validate", str(f), "--print", *WITH_PLUGIN))
                self.assertEqual(errors(resolved), [])

    def test_what_the_reader_refuses_is_invalid(self):
        base = load((SRC / "configs" / "default.yaml").read_text())
        self.assertEqual(errors(base), [])
        cases = {
            "unknown top-level key": lambda d: d.update(colour="red"),
            "unknown plant key": lambda d: d["robots"]["plant"].update(mass_kg=3),
            "plant key out of range": lambda d: d["robots"]["plant"].update(r_m=-0.05),
            "unknown plant model": lambda d: d["robots"]["plant"].update(model="hovercraft"),
            "unknown tracker": lambda d: d["robots"].update(tracker="magic"),
            "tracker key of another kind": lambda d: d["robots"].update(
                tracker={"type": "dynamic_fl", "kp_1ps2": 1}),
            "a law's key without the law": lambda d: d["consensus"].update(max_norm=1.0),
            "robots.count is not an integer": lambda d: d["robots"].update(count=2.5),
            "dt_s is zero": lambda d: d["time"].update(dt_s=0),
            "trajectory key of another kind": lambda d: d["leader"].update(side_m=2),
            "an unknown jitter model": lambda d: d.update(network={"jitter": "pink"}),
            "a kill of an unknown process": lambda d: d.update(faults=[{"at_s": 1, "kill": "monitor"}]),
            "graph without topology": lambda d: d.update(graph={"directed": True}),
        }
        for name, change in cases.items():
            with self.subTest(case=name):
                doc = copy.deepcopy(base)
                change(doc)
                self.assertNotEqual(errors(doc), [], name)


if __name__ == "__main__":
    unittest.main(verbosity=2)

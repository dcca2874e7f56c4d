"""docker/: what docker would run, checked without docker (Docker is not on the test machine).

The entrypoint itself is run by tests/hosts/netns_run.sh in two network namespaces. Here: the
compose file and docker/scenario.yaml agree (every container's address is its hosts entry's,
every process is in exactly one container, the robots join the launcher's address), the
scenario is valid, and the Dockerfile builds with the project's own setup script.

    test_docker.py FORMATION_EXECUTABLE SOURCE_DIR
"""
import subprocess
import sys
import unittest
from pathlib import Path

import yaml

FORMATION = sys.argv.pop(1)
SRC = Path(sys.argv.pop(1))
DOCKER = SRC / "docker"


class DockerFiles(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.compose = yaml.safe_load((DOCKER / "compose.yaml").read_text())
        cls.scenario = yaml.safe_load((DOCKER / "scenario.yaml").read_text())
        cls.hosts = {h["name"]: h for h in cls.scenario["hosts"]}

    def test_scenario_is_valid_and_resolves_every_process_to_one_container(self):
        out = subprocess.run([FORMATION, "validate", str(DOCKER / "scenario.yaml"), "--print"],
                             capture_output=True, text=True)
        self.assertEqual(out.returncode, 0, out.stderr)
        resolved = yaml.safe_load(out.stdout)
        placed = [p for h in resolved["hosts"] for p in h["runs"]]
        n = resolved["robots"]["count"]
        expected = ["launcher", "monitor", "leader"] + [f"{k}{i}" for i in range(n) for k in ("plant", "agent")]
        self.assertEqual(sorted(placed), sorted(expected))

    def test_every_container_is_a_host_at_its_address(self):
        services = self.compose["services"]
        self.assertEqual(set(services), set(self.hosts))
        for name, s in services.items():
            address = s["networks"]["formation"]["ipv4_address"]
            self.assertEqual(address, self.hosts[name]["address"], name)
            self.assertEqual(s["environment"]["FORMATION_ADDRESS"], address, name)

    def test_robots_join_the_launchers_container(self):
        services = self.compose["services"]
        launcher = [n for n, h in self.hosts.items() if "launcher" in h["runs"]]
        self.assertEqual(launcher, ["base"])
        self.assertEqual(services["base"]["command"][0], "launcher")
        for name, s in services.items():
            env = s["environment"]
            self.assertEqual(env["FORMATION_LAUNCHER"], self.hosts["base"]["address"], name)
            self.assertEqual(env["FORMATION_DOMAIN"], services["base"]["environment"]["FORMATION_DOMAIN"])
            # One discovery mode for all: a simple joiner cannot reach a server launcher.
            self.assertEqual(env["FORMATION_DISCOVERY"], "${FORMATION_DISCOVERY:-}", name)
            if name != "base":
                self.assertEqual(s["command"], ["join"], name)
                self.assertIn("NET_ADMIN", s["cap_add"], name)

    def test_network_holds_every_address(self):
        import ipaddress
        subnet = ipaddress.ip_network(self.compose["networks"]["formation"]["ipam"]["config"][0]["subnet"])
        for h in self.hosts.values():
            self.assertIn(ipaddress.ip_address(h["address"]), subnet, h["name"])

    def test_dockerfile_is_debian_12_built_by_the_setup_script(self):
        text = (DOCKER / "Dockerfile").read_text()
        self.assertIn("FROM debian:12", text)
        self.assertIn("scripts/setup.sh", text)
        self.assertIn('ENTRYPOINT ["/formation/docker/entrypoint.sh"]', text)
        self.assertTrue((DOCKER / "entrypoint.sh").stat().st_mode & 0o111, "entrypoint.sh is not executable")


if __name__ == "__main__":
    unittest.main(verbosity=2)

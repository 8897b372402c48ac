#!/usr/bin/python3
"""System test of flyshift-optimal's command line, and of its CSVs through flyshift-plot front.

    /usr/bin/python3 tests/optimal/test_optimal_cli.py  (FLYSHIFT_OPTIMAL, FLYSHIFT_PLOT and
    FLYSHIFT_SCENARIO_DIR name the tools and tools/sim/scenarios/closed_loop)
"""

import csv
import os
import subprocess
import tempfile
import unittest

TOOL = os.environ["FLYSHIFT_OPTIMAL"]
PLOT = os.environ["FLYSHIFT_PLOT"]
SCENARIOS = os.environ["FLYSHIFT_SCENARIO_DIR"]


def run(*args, tool=TOOL):
    done = subprocess.run([tool, *args], capture_output=True, text=True, timeout=900)
    return done.returncode, done.stdout, done.stderr


class BadInput(unittest.TestCase):
    """Each bad argument: exit 2, one message naming the option or file, nothing computed."""

    def assert_usage_error(self, args, *needles):
        code, out, err = run("front", *args)
        self.assertEqual(code, 2, f"stdout {out!r} stderr {err!r}")
        self.assertNotIn("w_E/kJ", out, "nothing was solved")
        self.assertTrue(err.startswith("flyshift-optimal: error: "), err)
        for needle in needles:
            self.assertIn(needle, err)

    def test_unknown_shift(self):
        self.assert_usage_error(["--shift", "4-5"], "--shift")

    def test_weights_must_ascend(self):
        self.assert_usage_error(["--energy-weights", "0.5,0.1"], "--energy-weights", "ascend")

    def test_negative_weight(self):
        self.assert_usage_error(["--w-gap", "-1"], "--w-gap")

    def test_csv_directory_missing(self):
        self.assert_usage_error(["--csv", "/nonexistent/dir"], "--csv", "/nonexistent/dir")

    def test_scenario_missing(self):
        self.assert_usage_error(["--scenario", "/nonexistent.toml"], "/nonexistent.toml")

    def test_unknown_strategy(self):
        self.assert_usage_error(
            ["--scenario", os.path.join(SCENARIOS, "upshift.toml"), "--strategies", "fastest"],
            "--strategies", "'fastest'")

    def test_malformed_scenario_names_file_and_line(self):
        with tempfile.NamedTemporaryFile("w", suffix=".toml", delete=False) as handle:
            handle.write('[scenario]\nname = "x"\nconfig = "fat"\nv0_kmh = "fast"\n')
        try:
            self.assert_usage_error(["--scenario", handle.name], handle.name, "v0_kmh")
        finally:
            os.unlink(handle.name)


class FrontOfThePaperTest(unittest.TestCase):
    """The paper's up-shift test, 1-2: front, bounds, strategies placed, CSVs, PNG."""

    def test_front_csvs_and_plot(self):
        with tempfile.TemporaryDirectory(prefix="flyshift-optimal-test.") as work:
            code, out, err = run("front", "--shift", "1-2", "--intervals", "8", "--scenario",
                                 os.path.join(SCENARIOS, "upshift.toml"), "--strategies",
                                 "max_power,amt_baseline", "--energy-weights", "0.02,0.2,2",
                                 "--csv", work)
            self.assertEqual(code, 0, err)
            self.assertIn("upshift, shift 1-2 from", out)
            self.assertIn("least clutch energy for a gap <= 15 %", out)
            self.assertIn("least gap depth at the AMT baseline's", out)
            self.assertIn("every shift against its bound", out)
            with open(os.path.join(work, "front_1-2.csv"), encoding="utf-8") as handle:
                rows = list(csv.DictReader(handle))
            weighted = [r for r in rows if r["kind"] == "weighted"]
            self.assertEqual(len(weighted), 3)
            self.assertTrue(all(r["converged"] == "1" for r in weighted))
            # The front: energy falls as its weight rises, the gap deepens.
            energies = [float(r["clutch_energy_kj"]) for r in weighted]
            gaps = [float(r["gap_depth_pct"]) for r in weighted]
            self.assertEqual(energies, sorted(energies, reverse=True))
            self.assertEqual(gaps, sorted(gaps))
            kinds = {r["kind"] for r in rows}
            self.assertIn("least_energy_for_gap", kinds)
            self.assertIn("least_gap_for_energy", kinds)
            bound = next(r for r in rows if r["kind"] == "least_energy_for_gap")
            self.assertLessEqual(float(bound["gap_depth_pct"]), 16.5)
            with open(os.path.join(work, "strategies_1-2.csv"), encoding="utf-8") as handle:
                placed = {r["strategy"]: r for r in csv.DictReader(handle)}
            self.assertEqual(set(placed), {"max_power", "amt_baseline"})
            self.assertGreater(float(placed["max_power"]["clutch_energy_kj"]), float(bound["clutch_energy_kj"]))
            self.assertTrue(os.path.isfile(os.path.join(work, "upshift_1-2_wE_0.2.csv")))
            self.assertTrue(os.path.isfile(os.path.join(work, "upshift_1-2_least_energy.csv")))

            code, out, err = run("front", work, "--out-dir", os.path.join(work, "png"), tool=PLOT)
            self.assertEqual(code, 0, err)
            png = os.path.join(work, "png", "front_1-2.png")
            self.assertGreater(os.path.getsize(png), 10_000)


if __name__ == "__main__":
    unittest.main()

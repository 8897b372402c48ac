#!/usr/bin/python3
"""System tests of tools/plot/flyshift-plot on small synthetic CSVs.

Run one group:  /usr/bin/python3 tests/plot/test_flyshift_plot.py Figures
(ctest registers each group as plot.<group>). The tool is found next to this repository's
tests, or through FLYSHIFT_PLOT.
"""

import math
import os
import struct
import subprocess
import sys
import tempfile
import time
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
TOOL = os.environ.get("FLYSHIFT_PLOT", os.path.join(HERE, "..", "..", "tools", "plot", "flyshift-plot"))

# The open-loop simulator's columns. The synthetic files put them in another order and add
# a column, as a closed-loop CSV may, to prove look-up by name.
COLUMNS = (
    "t_s,w_e_rad_s,w_p_rad_s,w_l_rad_s,w_f_rad_s,v_kmh,a_m_s2,gear,clutch_state,T_e_nm,"
    "T_cl_nm,T_l_nm,E_f_j,engine_rpm,tvo,clutch_capacity_nm,clutch_command_nm,gear_command,"
    "gear_phase,E_clutch_j"
).split(",")
SHUFFLED = COLUMNS[::-1] + ["observer_grade_pct"]

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
FIGURE_SIZE_PX = (1200, 720)  # 10 x 6 in at 120 dpi, the tool's common figure size
FIGURES = {
    "downshift": ("fig09_flywheel_speed_clutch.png", "fig10_acceleration.png"),
    "upshift": ("fig11_vehicle_speed.png", "fig12_flywheel_speed.png", "fig13_engine_torque.png"),
}


def synthetic_rows(car, rows, dt, shift_at, shift_len):
    """A plausible run: speed rising through 100 km/h, one shift with the clutch open then slipping.

    Values need only be shaped like the simulator's, not be physics: the tests check the
    tool's plumbing, the real-data PNGs are checked by eye.
    """
    flywheel = car == "fat"
    for k in range(rows):
        t = k * dt
        in_shift = shift_at <= t < shift_at + shift_len
        state = "locked"
        if in_shift:
            state = "open" if t < shift_at + shift_len / 2 else "slipping"
        v = 10.0 + 100.0 * t / (rows * dt * 0.8)
        command = 0.0 if state == "open" else (200.0 if state == "slipping" else 400.0)
        values = {
            "t_s": f"{t:.4f}",
            "w_e_rad_s": "300",
            "w_p_rad_s": "300",
            "w_l_rad_s": f"{v / 3.6 / 0.3 * 3.5:.6g}",
            "w_f_rad_s": f"{(200.0 * math.sin(t) if flywheel else 0.0):.6g}",
            "v_kmh": f"{v:.6g}",
            "a_m_s2": f"{(-0.5 if in_shift and not flywheel else 1.0):.6g}",
            "gear": "0" if state == "open" else ("2" if t >= shift_at else "1"),
            "clutch_state": state,
            "T_e_nm": "-20" if in_shift and not flywheel else "100",
            "T_cl_nm": f"{command:.6g}",
            "T_l_nm": "50",
            "E_f_j": "1000",
            "engine_rpm": "3000",
            "tvo": "0.7",
            "clutch_capacity_nm": f"{command:.6g}",
            "clutch_command_nm": f"{command:.6g}",
            "gear_command": "2" if t >= shift_at else "1",
            "gear_phase": "neutral" if state == "open" else "engaged",
            "E_clutch_j": "0",
            "observer_grade_pct": "0.0",
        }
        yield ",".join(values[c] for c in SHUFFLED)


def write_csv(path, car, rows=600, dt=0.01):
    """Write a synthetic trajectory of `car` ('fat' or 'mt') and return its path."""
    with open(path, "w", encoding="utf-8") as handle:
        handle.write(",".join(SHUFFLED) + "\n")
        for line in synthetic_rows(car, rows, dt, shift_at=rows * dt * 0.4, shift_len=rows * dt * 0.2):
            handle.write(line + "\n")
    return path


def copy_with_cell(src, dst, line, column, value):
    """Copy CSV `src` to `dst` with the cell of `column` on 1-based `line` set to `value`."""
    with open(src, encoding="utf-8") as handle:
        lines = handle.read().splitlines()
    index = lines[0].split(",").index(column)
    cells = lines[line - 1].split(",")
    cells[index] = value
    lines[line - 1] = ",".join(cells)
    with open(dst, "w", encoding="utf-8") as handle:
        handle.write("\n".join(lines) + "\n")
    return dst


def png_size(path):
    """(width, height) from the IHDR chunk, after checking the PNG is complete (ends in IEND)."""
    with open(path, "rb") as handle:
        data = handle.read()
    if len(data) < 45 or not data.startswith(PNG_MAGIC):
        raise AssertionError(f"{path}: not a PNG (magic bytes)")
    length, kind = struct.unpack(">I4s", data[8:16])
    if kind != b"IHDR" or length != 13:
        raise AssertionError(f"{path}: first chunk is not IHDR")
    if data[-12:-4] != b"\x00\x00\x00\x00IEND":
        raise AssertionError(f"{path}: truncated PNG (no IEND chunk at the end)")
    return struct.unpack(">II", data[16:24])


def run_tool(*args):
    """Run the tool; return (exit status, stdout, stderr)."""
    done = subprocess.run([TOOL, *args], capture_output=True, text=True, timeout=300)
    return done.returncode, done.stdout, done.stderr


class ToolTestCase(unittest.TestCase):
    """A fresh temporary directory per test, with a FAT and an MT CSV in it."""

    def setUp(self):
        self._tmp = tempfile.TemporaryDirectory(prefix="flyshift-plot-test.")
        self.dir = self._tmp.name
        self.fat = write_csv(os.path.join(self.dir, "fat.csv"), "fat")
        self.mt = write_csv(os.path.join(self.dir, "mt.csv"), "mt")
        self.out = os.path.join(self.dir, "out")

    def tearDown(self):
        self._tmp.cleanup()

    def figures(self, manoeuvre, fat=None, mt=None, *extra):
        return run_tool("figures", "--fat", fat or self.fat, "--mt", mt or self.mt,
                        "--manoeuvre", manoeuvre, "--out-dir", self.out, *extra)

    def assert_ok(self, result):
        status, _, err = result
        self.assertEqual(status, 0, f"tool failed: {err}")
        self.assertEqual(err, "", "a successful run prints nothing on stderr")

    def assert_figure(self, path, size=FIGURE_SIZE_PX):
        self.assertTrue(os.path.isfile(path), f"{path} missing")
        self.assertGreater(os.path.getsize(path), 10_000, f"{path}: suspiciously small")
        self.assertEqual(png_size(path), size)

    def listing(self, directory):
        return sorted(os.listdir(directory)) if os.path.isdir(directory) else []


class Figures(ToolTestCase):
    """Both manoeuvres draw their figures as complete PNGs of the common size."""

    def test_downshift(self):
        self.assert_ok(self.figures("downshift"))
        for name in FIGURES["downshift"]:
            self.assert_figure(os.path.join(self.out, name))
        self.assertEqual(self.listing(self.out), sorted(FIGURES["downshift"]), "no stray files")

    def test_upshift(self):
        status, out, err = self.figures("upshift")
        self.assert_ok((status, out, err))
        for name in FIGURES["upshift"]:
            self.assert_figure(os.path.join(self.out, name))
            self.assertIn(name, out, "written paths are listed on stdout")
        self.assertEqual(self.listing(self.out), sorted(FIGURES["upshift"]), "no stray files")

    def test_rerun_replaces(self):
        self.assert_ok(self.figures("upshift"))
        self.assert_ok(self.figures("upshift"))
        self.assertEqual(self.listing(self.out), sorted(FIGURES["upshift"]))

    def test_car_never_reaching_100_kmh(self):
        slow = os.path.join(self.dir, "slow.csv")
        with open(self.mt, encoding="utf-8") as src, open(slow, "w", encoding="utf-8") as dst:
            header = src.readline()
            dst.write(header)
            v = header.strip().split(",").index("v_kmh")
            for line in src:
                cells = line.rstrip("\n").split(",")
                cells[v] = f"{float(cells[v]) * 0.5:.6g}"
                dst.write(",".join(cells) + "\n")
        self.assert_ok(self.figures("upshift", self.fat, slow))
        self.assert_figure(os.path.join(self.out, "fig11_vehicle_speed.png"))

    def test_shebang_is_debian_python(self):
        with open(TOOL, encoding="utf-8") as handle:
            self.assertEqual(handle.readline().strip(), "#!/usr/bin/python3")


class Trace(ToolTestCase):
    """Any columns against time, state columns included, one panel each."""

    def test_three_columns(self):
        png = os.path.join(self.dir, "trace.png")
        self.assert_ok(run_tool("trace", self.fat, "--columns", "v_kmh, clutch_state,observer_grade_pct",
                                "--out", png))
        width, height = png_size(png)
        self.assertEqual(width, FIGURE_SIZE_PX[0])
        self.assertGreater(height, FIGURE_SIZE_PX[1], "three panels are taller than one figure")
        self.assertEqual(self.listing(self.dir), ["fat.csv", "mt.csv", "trace.png"])

    def test_state_codes_accepted(self):
        path = os.path.join(self.dir, "codes.csv")
        with open(path, "w", encoding="utf-8") as handle:
            handle.write("t_s,clutch_state,x\n0,0,1\n0.5,2,2\n1,1,3\n")
        self.assert_ok(run_tool("trace", path, "--columns", "clutch_state,x",
                                "--out", os.path.join(self.dir, "codes.png")))


class BadInput(ToolTestCase):
    """Each bad input: one stderr line naming the problem, non-zero exit, nothing written."""

    def write(self, name, text):
        path = os.path.join(self.dir, name)
        with open(path, "w", encoding="utf-8") as handle:
            handle.write(text)
        return path

    def assert_rejected(self, result, *needles, status=1):
        code, out, err = result
        self.assertEqual(code, status, f"exit status; stderr was: {err!r}")
        self.assertEqual(out, "")
        lines = err.splitlines()
        self.assertEqual(len(lines), 1, f"one line on stderr, got: {err!r}")
        self.assertTrue(lines[0].startswith("flyshift-plot: error: "), lines[0])
        for needle in needles:
            self.assertIn(needle, lines[0])
        self.assertEqual(self.listing(self.out), [], "no output (and no temporary file) left")

    def test_missing_file(self):
        missing = os.path.join(self.dir, "nope.csv")
        self.assert_rejected(self.figures("upshift", missing), "nope.csv", "cannot open")
        self.assertFalse(os.path.exists(self.out), "bad input does not create the output directory")

    def test_empty_file(self):
        self.assert_rejected(self.figures("downshift", self.write("empty.csv", "")), "empty.csv", "empty")

    def test_header_only(self):
        path = self.write("header.csv", ",".join(COLUMNS) + "\n")
        self.assert_rejected(self.figures("downshift", path), "header.csv", "no data rows")

    def test_missing_column(self):
        path = self.write("few.csv", "t_s,v_kmh,T_e_nm,clutch_state\n0,10,100,locked\n")
        self.assert_rejected(self.figures("upshift", path), "few.csv:1", "'w_f_rad_s'", "FAT")
        self.assert_rejected(self.figures("downshift", self.fat, path), "few.csv:1", "'a_m_s2'", "MT")

    def test_non_numeric_cell(self):
        path = copy_with_cell(self.fat, os.path.join(self.dir, "text.csv"), 6, "v_kmh", "fast")
        self.assert_rejected(self.figures("upshift", path), "text.csv:6", "'v_kmh'", "'fast'")

    def test_not_finite(self):
        path = self.write("nan.csv", "t_s,v_kmh\n0,1\n0.1,nan\n")
        self.assert_rejected(run_tool("trace", path, "--columns", "v_kmh", "--out",
                                      os.path.join(self.out, "x.png")), "nan.csv:3", "finite")

    def test_unknown_state(self):
        path = self.write("state.csv", "t_s,clutch_state\n0,locked\n0.1,welded\n")
        self.assert_rejected(run_tool("trace", path, "--columns", "clutch_state", "--out",
                                      os.path.join(self.out, "x.png")), "state.csv:3", "'welded'")

    def test_ragged_row(self):
        path = self.write("ragged.csv", "t_s,v_kmh\n0,1\n0.1,2,3\n")
        self.assert_rejected(run_tool("trace", path, "--columns", "v_kmh", "--out",
                                      os.path.join(self.out, "x.png")), "ragged.csv:3", "3 fields")

    def test_time_backwards(self):
        path = self.write("back.csv", "t_s,v_kmh\n0,1\n0.2,2\n0.1,3\n")
        self.assert_rejected(run_tool("trace", path, "--columns", "v_kmh", "--out",
                                      os.path.join(self.out, "x.png")), "back.csv:4", "backwards")

    def test_unknown_trace_column(self):
        self.assert_rejected(run_tool("trace", self.fat, "--columns", "v_kmh,warp_factor", "--out",
                                      os.path.join(self.out, "x.png")), "'warp_factor'", "missing column")

    def test_unknown_option(self):
        self.assert_rejected(self.figures("upshift", None, None, "--colour", "red"), "--colour", status=2)

    def test_unknown_manoeuvre(self):
        self.assert_rejected(self.figures("sideways"), "sideways", status=2)

    def test_trace_output_directory_missing(self):
        self.assert_rejected(run_tool("trace", self.fat, "--columns", "v_kmh", "--out",
                                      os.path.join(self.out, "deeper", "x.png")), "does not exist")


class KeepsEarlierOutput(ToolTestCase):
    """A failed run leaves earlier PNGs byte for byte as they were."""

    def test_bad_mt_after_good_run(self):
        self.assert_ok(self.figures("upshift"))
        before = {}
        for name in FIGURES["upshift"]:
            with open(os.path.join(self.out, name), "rb") as handle:
                before[name] = handle.read()
        # Late in the file, so the tool has read most of it before it finds the fault.
        broken = copy_with_cell(self.mt, os.path.join(self.dir, "broken.csv"), 590, "T_e_nm", "oops")
        status, _, err = self.figures("upshift", self.fat, broken)
        self.assertNotEqual(status, 0)
        self.assertIn("broken.csv", err)
        self.assertEqual(self.listing(self.out), sorted(FIGURES["upshift"]), "no temporary files left")
        for name, data in before.items():
            with open(os.path.join(self.out, name), "rb") as handle:
                self.assertEqual(handle.read(), data, f"{name} changed by a failed run")

    def test_png_name_taken_by_directory(self):
        # The last figure's name is a directory: found before any PNG is renamed into place,
        # so the first two keep their earlier content although this run's would differ.
        self.assert_ok(self.figures("upshift"))
        before = {}
        for name in FIGURES["upshift"][:2]:
            with open(os.path.join(self.out, name), "rb") as handle:
                before[name] = handle.read()
        blocked = os.path.join(self.out, FIGURES["upshift"][2])
        os.unlink(blocked)
        os.mkdir(blocked)
        other = write_csv(os.path.join(self.dir, "other.csv"), "mt", rows=300, dt=0.02)
        status, out, err = self.figures("upshift", self.fat, other)
        self.assertEqual(status, 1, err)
        self.assertEqual(out, "")
        self.assertEqual(err.splitlines(), [f"flyshift-plot: error: {blocked}: is a directory, "
                                            "expected a PNG file name"])
        self.assertEqual(self.listing(self.out), sorted(FIGURES["upshift"]), "no temporary files left")
        for name, data in before.items():
            with open(os.path.join(self.out, name), "rb") as handle:
                self.assertEqual(handle.read(), data, f"{name} changed by a failed run")



FRONT_HEADER = "kind,energy_weight_per_kj,converged,duration_s,gap_depth_pct,gap_length_s,clutch_energy_kj,cost"
FRONT_ROWS = (
    "weighted,0.02,1,0.86,4.0,0,20.3,1.28",
    "weighted,0.5,1,1.33,30.6,0.6,16.6,9.9",
    "weighted,2,1,1.89,142.1,1.6,12.5,32.0",
    "least_energy_for_gap,15,1,1.73,15.5,0.1,16.4,16.5",
    "least_gap_for_energy,6.72,1,3.0,93.8,2.6,6.7,7.0",
)
STRATEGY_HEADER = (
    "strategy,duration_s,gap_depth_pct,gap_length_s,clutch_energy_kj,peak_jerk_m_s3,"
    "nearest_energy_weight_per_kj,cost_over_optimum_pct"
)
STRATEGY_ROWS = ("max_power,1.8,6.8,0,26.7,5.9,0.2,50.8", "amt_baseline,1.04,100,0.46,6.7,26.6,2,-43.6")
FRONT_FIGURE_PX = (1560, 720)  # 13 x 6 in at 120 dpi: two panels side by side


class Fronts(ToolTestCase):
    """`front` draws one PNG per shift of a flyshift-optimal --csv directory; bad input is refused."""

    def write_front(self, label, rows=FRONT_ROWS, strategies=STRATEGY_ROWS):
        with open(os.path.join(self.dir, f"front_{label}.csv"), "w", encoding="utf-8") as handle:
            handle.write(FRONT_HEADER + "\n" + "\n".join(rows) + "\n")
        if strategies is not None:
            with open(os.path.join(self.dir, f"strategies_{label}.csv"), "w", encoding="utf-8") as handle:
                handle.write(STRATEGY_HEADER + "\n" + "\n".join(strategies) + "\n")

    def front(self):
        return run_tool("front", self.dir, "--out-dir", self.out)

    def test_one_png_per_shift(self):
        self.write_front("1-2")
        self.write_front("2-3", strategies=None)  # a front without strategies placed on it
        result = self.front()
        self.assert_ok(result)
        self.assertEqual(self.listing(self.out), ["front_1-2.png", "front_2-3.png"])
        for name in ("front_1-2.png", "front_2-3.png"):
            self.assert_figure(os.path.join(self.out, name), FRONT_FIGURE_PX)
        self.assertEqual(result[1].splitlines(), [os.path.join(self.out, n) for n in ("front_1-2.png", "front_2-3.png")])

    def assert_refused(self, *needles):
        code, out, err = self.front()
        self.assertEqual(code, 1, err)
        self.assertEqual(out, "")
        self.assertEqual(len(err.splitlines()), 1, err)
        for needle in needles:
            self.assertIn(needle, err)
        self.assertEqual(self.listing(self.out), [], "nothing written on bad input")

    def test_no_front_in_directory(self):
        self.assert_refused("no front_<shift>.csv")

    def test_bad_number_names_file_line_and_column(self):
        self.write_front("1-2")
        self.write_front("2-3", rows=("weighted,0.02,1,0.86,four,0,20.3,1.28",))
        self.assert_refused("front_2-3.csv:2", "gap_depth_pct", "'four'")

    def test_unknown_kind(self):
        self.write_front("1-2", rows=("optimal,0.02,1,0.86,4.0,0,20.3,1.28",))
        self.assert_refused("front_1-2.csv:2", "kind 'optimal'")

    def test_strategies_missing_column(self):
        self.write_front("1-2")
        with open(os.path.join(self.dir, "strategies_1-2.csv"), "w", encoding="utf-8") as handle:
            handle.write("strategy,duration_s\nmax_power,1.8\n")
        self.assert_refused("strategies_1-2.csv:1", "missing column 'gap_depth_pct'")


class Large(ToolTestCase):
    """40 s at 1 ms, both cars: the size of the paper's up-shift run, in reasonable time."""

    def test_forty_thousand_rows(self):
        fat = write_csv(os.path.join(self.dir, "big_fat.csv"), "fat", rows=40_000, dt=0.001)
        mt = write_csv(os.path.join(self.dir, "big_mt.csv"), "mt", rows=40_000, dt=0.001)
        start = time.monotonic()
        self.assert_ok(self.figures("upshift", fat, mt))
        elapsed = time.monotonic() - start
        for name in FIGURES["upshift"]:
            self.assert_figure(os.path.join(self.out, name))
        # About 1.5 s on an idle core; the bound leaves room for a loaded CI machine.
        self.assertLess(elapsed, 30.0)


if __name__ == "__main__":
    unittest.main()

"""scripts/gridcode_report.py's loading of config/gridcodes/*.toml: the shipped codes load, an unknown table
or key is refused naming it and the allowed ones, and the report then exits 2 without writing anything.

    PYTHONPATH=scripts /usr/bin/python3 -m unittest -v test_gridcode_report   (from tests/scripts/)
"""
import contextlib
import io
import json
import os
import shutil
import tempfile
import unittest

import gridcode_report as g

SHIPPED = os.path.join(g.ROOT, "config", "gridcodes")


class GridCodeFile(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="gridcode_test_")

    def tearDown(self):
        shutil.rmtree(self.dir)

    def write(self, name, text):
        path = os.path.join(self.dir, name)
        with open(path, "w") as f:
            f.write(text)
        return path

    def shipped_with(self, name, old, new):
        with open(os.path.join(SHIPPED, name)) as f:
            text = f.read()
        self.assertIn(old, text)
        return self.write(name, text.replace(old, new, 1))

    def refused(self, path):
        with self.assertRaises(g.GridCodeError) as cm:
            g.load_code(path)
        return str(cm.exception)

    def test_EveryShippedGridCodeLoads(self):
        codes = g.load_codes("all")
        self.assertEqual(sorted(codes), ["ieee2800", "rfg"])
        for f in sorted(os.listdir(SHIPPED)):
            g.load_code(os.path.join(SHIPPED, f))

    def test_AnUnknownTableIsRefusedNamingItAndTheAllowedOnes(self):
        p = self.shipped_with("ieee2800_2022.toml", "[current_injection]", "[current_injections]")
        msg = self.refused(p)
        self.assertIn(p + ": current_injections: unknown table (allowed: ", msg)
        self.assertIn("current_injection, frequency_ride_through, name, title, voltage_ride_through)", msg)

    def test_AnUnknownKeyIsRefusedNamingItAndTheAllowedOnes(self):
        p = self.shipped_with("ieee2800_2022.toml", "step_response_cycles", "step_respones_cycles")
        self.assertIn(p + ": current_injection.step_respones_cycles: unknown key (allowed: i_neg_angle_deg, "
                      "settling_cycles, source, step_response_cycles)", self.refused(p))
        p = self.shipped_with("entsoe_rfg_2016.toml", 'name = "rfg"', 'name = "rfg"\nversion = 2')
        self.assertIn(p + ": version: unknown key (allowed: ", self.refused(p))
        p = self.shipped_with("ieee2800_2022.toml", "t_s = 0.32,", "t_sec = 0.32,")
        self.assertIn(p + ": voltage_ride_through.bands[0].t_sec: unknown key (allowed: region, t_s, v_max_pu, v_min_pu)",
                      self.refused(p))

    def test_AMissingTableOrAWrongShapeIsRefused(self):
        p = self.write("short.toml", 'name = "x"\ntitle = "x"\n[voltage_ride_through]\nsource = "s"\n')
        self.assertIn(p + ": frequency_ride_through: missing", self.refused(p))
        p = self.write("flat.toml", 'name = "x"\ntitle = "x"\nvoltage_ride_through = 1\n')
        self.assertIn(p + ": voltage_ride_through: expected a table", self.refused(p))

    def test_TheReportRefusesABadGridCodeFileWithExit2AndWritesNothing(self):
        root = os.path.join(self.dir, "root")
        os.makedirs(os.path.join(root, "config", "gridcodes"))
        shutil.copy(os.path.join(SHIPPED, "ieee2800_2022.toml"), os.path.join(root, "config", "gridcodes"))
        with open(os.path.join(root, "config", "gridcodes", "rfg.toml"), "w") as f:
            f.write('name = "rfg"\ntitle = "t"\n[voltage_ride_through]\nsourc = "s"\n[frequency_ride_through]\n')
        out = os.path.join(self.dir, "out")
        os.makedirs(out)
        with open(os.path.join(out, "results.json"), "w") as f:
            json.dump({"rows": [], "cases": []}, f)
        saved, g.ROOT = g.ROOT, root
        err = io.StringIO()
        try:
            with contextlib.redirect_stderr(err):
                rc = g.main([out])
        finally:
            g.ROOT = saved
        self.assertEqual(rc, 2)
        self.assertIn("rfg.toml: voltage_ride_through.sourc: unknown key (allowed: ", err.getvalue())
        self.assertFalse(os.path.exists(os.path.join(out, "gridcode")))


if __name__ == "__main__":
    unittest.main()

#!/usr/bin/env python3
"""Unit tests of pipeline/pulmo_prm.py, the scripts' one .prm reader (issue 18).
Standard library only: python3 tests/unit/pipeline/test_pulmo_prm.py (ctest
unit.pipeline.pulmo_prm)."""
import os
import subprocess
import sys
import tempfile
import textwrap
import unittest

PIPELINE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..", "pipeline")
sys.path.insert(0, PIPELINE)
import pulmo_prm  # noqa: E402

CLI = os.path.join(PIPELINE, "pulmo_prm.py")
DATA = os.path.join(PIPELINE, "..", "data")


class PrmTest(unittest.TestCase):
    def setUp(self):
        self._dir = tempfile.TemporaryDirectory()
        self.dir = self._dir.name

    def tearDown(self):
        self._dir.cleanup()

    def write(self, name, text):
        path = os.path.join(self.dir, name)
        with open(path, "w") as f:
            f.write(textwrap.dedent(text))
        return path

    def cli(self, *args):
        return subprocess.run([sys.executable, CLI] + list(args), capture_output=True, text=True)


class Parsing(PrmTest):
    def test_same_key_in_two_subsections(self):
        # the old readers' bug: the first 'set half thickness' of any subsection won
        p = self.write("a.prm", """\
            subsection post
              set half thickness = 0.001
            end
            subsection valve
              set half thickness = 0.0025
            end
            subsection physics
              set density = 1060
            end
            subsection valve
              set density factor = 0.05
            end
            """)
        prm = pulmo_prm.read(p)
        self.assertEqual(prm["post/half thickness"], "0.001")
        self.assertEqual(prm["valve/half thickness"], "0.0025")
        self.assertEqual(prm["physics/density"], "1060")
        self.assertEqual(prm["valve/density factor"], "0.05")
        self.assertNotIn("half thickness", prm)
        self.assertNotIn("valve/density", prm)

    def test_nesting_and_top_level(self):
        p = self.write("a.prm", """\
            set top = 1
            subsection chambers
              subsection LV
                set V0 = 42
              end
              subsection RV
                set V0 = 10
              end
              set count = 2
            end
            set after = 3
            """)
        self.assertEqual(pulmo_prm.read(p), {"top": "1", "chambers/LV/V0": "42", "chambers/RV/V0": "10",
                                             "chambers/count": "2", "after": "3"})

    def test_comments_blank_lines_and_whitespace(self):
        p = self.write("a.prm", "# header\n\n   \t\nsubsection   time  # the clock\n"
                                "\tset   time step   =   1e-4   # comment to end of line\n"
                                "  # set end time = 9\n  end   # closes time\r\n")
        self.assertEqual(pulmo_prm.read(p), {"time/time step": "1e-4"})

    def test_values_verbatim(self):
        p = self.write("a.prm", """\
            subsection boundary conditions
              set pressure = inlet: p_in; outlet_1: p_out; outlet_2: 0
              set expression = a = b == c
              set list = 1, 2,3 , 4
              set empty =
            end
            subsection linear solver
              set preconditioner rebuild every = 100
            end
            """)
        prm = pulmo_prm.read(p)
        self.assertEqual(prm["boundary conditions/pressure"], "inlet: p_in; outlet_1: p_out; outlet_2: 0")
        self.assertEqual(prm["boundary conditions/expression"], "a = b == c")
        self.assertEqual(prm["boundary conditions/list"], "1, 2,3 , 4")
        self.assertEqual(prm["boundary conditions/empty"], "")
        self.assertEqual(prm["linear solver/preconditioner rebuild every"], "100")

    def test_later_file_overrides(self):
        a = self.write("a.prm", """\
            subsection valve
              set coupling = explicit
              set open fraction = 1
            end
            subsection time
              set time step = 0.004
            end
            """)
        b = self.write("b.prm", """\
            subsection valve
              set open fraction = 0.6
            end
            """)
        prm = pulmo_prm.read(a, b)
        self.assertEqual(prm["valve/open fraction"], "0.6")
        self.assertEqual(prm["valve/coupling"], "explicit")
        self.assertEqual(prm["time/time step"], "0.004")
        self.assertEqual(pulmo_prm.read(b, a)["valve/open fraction"], "1")
        # a key set twice in one file: the last assignment wins, as in the stages
        c = self.write("c.prm", "set k = 1\nset k = 2\n")
        self.assertEqual(pulmo_prm.read(c)["k"], "2")

    def test_get_and_get_float(self):
        a = self.write("a.prm", "subsection time\n  set time step = 0.004\n  set mode = on\nend\n")
        b = self.write("b.prm", "subsection time\n  set time step = 0.002\nend\n")
        prm = pulmo_prm.read(a)
        self.assertEqual(pulmo_prm.get(prm, "time/time step"), "0.004")
        self.assertEqual(pulmo_prm.get(a, "time/time step"), "0.004")
        self.assertEqual(pulmo_prm.get([a, b], "time/time step"), "0.002")
        self.assertEqual(pulmo_prm.get((b, a), "time/time step"), "0.004")
        self.assertIsNone(pulmo_prm.get(prm, "time step"))
        self.assertEqual(pulmo_prm.get(prm, "time/end time", "x"), "x")
        self.assertEqual(pulmo_prm.get_float([a, b], "time/time step"), 0.002)
        self.assertEqual(pulmo_prm.get_float(prm, "time/end time", 1.5), 1.5)
        self.assertIsNone(pulmo_prm.get_float(prm, "time/end time"))
        with self.assertRaisesRegex(ValueError, "time/mode"):
            pulmo_prm.get_float(prm, "time/mode")

    def test_shipped_files(self):
        # every .prm under data/ reads, and the FSI defaults with a case file over them
        # give the case's value and the defaults' time step
        count = 0
        for root, _, files in os.walk(DATA):
            for f in files:
                if f.endswith(".prm"):
                    pulmo_prm.read(os.path.join(root, f))
                    count += 1
        self.assertGreater(count, 10)
        defaults = os.path.join(DATA, "defaults", "fsi.demo.prm")
        case = self.write("fsi.demo.prm", "subsection valve\n  set initial curvature term = -218.555\nend\n")
        prm = pulmo_prm.read(defaults, case)
        self.assertEqual(pulmo_prm.get_float(prm, "time/time step"), 0.004)
        self.assertEqual(pulmo_prm.get_float(prm, "valve/half thickness"), 0.0025)
        self.assertEqual(pulmo_prm.get_float(prm, "physics/density"), 1060)
        self.assertEqual(prm["valve/initial curvature term"], "-218.555")  # the case's, over auto
        self.assertEqual(pulmo_prm.read(defaults)["valve/initial curvature term"], "auto")


class Errors(PrmTest):
    def assertError(self, text, pattern):
        p = self.write("bad.prm", text)
        with self.assertRaises(ValueError) as cm:
            pulmo_prm.read(p)
        self.assertRegex(str(cm.exception), pattern.replace("FILE", p.replace("\\", "\\\\")))
        self.assertEqual(len(str(cm.exception).splitlines()), 1)

    def test_end_without_subsection(self):
        self.assertError("subsection a\n  set x = 1\nend\nend\n", r"^FILE:4: 'end' without a matching 'subsection'")

    def test_subsection_never_closed(self):
        self.assertError("set y = 2\nsubsection a\n  subsection b\n  end\n  set x = 1\n",
                         r"^FILE:2: subsection 'a' is never closed with 'end'")

    def test_unreadable_line(self):
        self.assertError("subsection a\n  set x = 1\n  x = 2\nend\n", r"^FILE:3: cannot read 'x = 2'")
        self.assertError("settle x = 2\n", r"^FILE:1: cannot read 'settle x = 2'")
        self.assertError("subsectiona\n", r"^FILE:1: cannot read 'subsectiona'")

    def test_set_without_equals_or_key(self):
        self.assertError("\n\nset x 1\n", r"^FILE:3: expected 'set key = value'")
        self.assertError("set = 1\n", r"^FILE:1: 'set' without a key")

    def test_subsection_without_name(self):
        self.assertError("subsection   # nothing\nend\n", r"^FILE:1: 'subsection' without a name")

    def test_missing_file(self):
        a = self.write("a.prm", "set x = 1\n")
        missing = os.path.join(self.dir, "nothing.prm")
        with self.assertRaisesRegex(ValueError, "nothing.prm"):
            pulmo_prm.read(a, missing)


class CommandLine(PrmTest):
    def test_get(self):
        a = self.write("a.prm", "subsection time\n  set time step = 1e-4 # dt\nend\n"
                                "subsection valve\n  set time step = 7\nend\n")
        b = self.write("b.prm", "subsection time\n  set time step = 5e-5\nend\n")
        r = self.cli(a, "--get", "time/time step")
        self.assertEqual((r.returncode, r.stdout, r.stderr), (0, "1e-4\n", ""))
        r = self.cli(a, b, "--get", "time/time step")
        self.assertEqual((r.returncode, r.stdout), (0, "5e-5\n"))
        r = self.cli(a, b, "--get", "valve/time step")
        self.assertEqual((r.returncode, r.stdout), (0, "7\n"))

    def test_get_absent(self):
        a = self.write("a.prm", "subsection time\n  set time step = 1e-4\nend\n")
        b = self.write("b.prm", "")
        r = self.cli(a, b, "--get", "time/end time")
        self.assertEqual((r.returncode, r.stdout), (1, ""))
        self.assertEqual(len(r.stderr.strip().splitlines()), 1)
        self.assertIn("'time/end time'", r.stderr)
        self.assertIn(a, r.stderr)
        self.assertIn(b, r.stderr)
        r = self.cli(a, "--get", "time step")  # a bare key is not a path
        self.assertEqual(r.returncode, 1)
        r = self.cli(a, "--get", "time/end time", "--default", "0.5")
        self.assertEqual((r.returncode, r.stdout), (0, "0.5\n"))
        r = self.cli(a, "--get", "time/end time", "--default", "")
        self.assertEqual((r.returncode, r.stdout), (0, "\n"))
        r = self.cli(a, "--get", "time/time step", "--default", "0.5")
        self.assertEqual((r.returncode, r.stdout), (0, "1e-4\n"))

    def test_dump(self):
        a = self.write("a.prm", "subsection s\n  set b = x = y; z\n  subsection t\n    set a = 1\n  end\nend\n")
        b = self.write("b.prm", "subsection s\n  set b = 2\nend\n")
        r = self.cli(a, b, "--dump")
        self.assertEqual((r.returncode, r.stdout), (0, "s/b = 2\ns/t/a = 1\n"))
        r = self.cli(a, "--dump")
        self.assertEqual(r.stdout, "s/b = x = y; z\ns/t/a = 1\n")

    def test_errors(self):
        bad = self.write("bad.prm", "subsection s\nend\nend\n")
        r = self.cli(bad, "--get", "s/x")
        self.assertEqual((r.returncode, r.stdout), (1, ""))
        self.assertEqual(r.stderr.strip().splitlines(), ["pulmo_prm: %s:3: 'end' without a matching 'subsection'" % bad])
        r = self.cli(os.path.join(self.dir, "nothing.prm"), "--dump")
        self.assertEqual(r.returncode, 1)
        self.assertIn("nothing.prm", r.stderr)
        self.assertEqual(len(r.stderr.strip().splitlines()), 1)
        r = self.cli(bad)  # neither --get nor --dump: a usage error
        self.assertNotEqual(r.returncode, 0)


if __name__ == "__main__":
    unittest.main(verbosity=2)

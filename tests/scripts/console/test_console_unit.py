"""Unit tests of svoc-console's pure parts (no network, no browser): the telemetry view and its grid
estimator, the page command -> svoc-fault argv translation and confirmations, access tokens, runs.
Run: build/venv/bin/python -m unittest tests/scripts/console/test_console_unit.py (PYTHONPATH=scripts/console)."""

import json
import math
import os
import stat
import struct
import tempfile
import unittest

from svoc_console import access, commands, names, procstat, runs, telemetry, udpm

SVOC_SIM = os.path.join(os.environ.get("SVOC_BUILD", "build"), "rt_app", "app", "svoc-sim")


def setUpModule():
    # The trip-cause names, as the server takes them at start (svoc-sim --list-names).
    telemetry.use_names(names.load(SVOC_SIM))


F_NOM, V_NOM = 50.0, 50.0
DT = 1e-3  # SVOC_TELEM: every 20th sample of 50 us


def grid_samples(t0, t1, f_hz, amp_pu=(1.0, 1.0, 1.0), dt=DT):
    n0, n1 = round(t0 / dt), round(t1 / dt)
    for n in range(n0, n1):
        t = n * dt
        yield n, t, [a * V_NOM * math.sqrt(2) * math.cos(2 * math.pi * f_hz * t - k * 2 * math.pi / 3)
                     for k, a in enumerate(amp_pu)]


def telem(n, t, vgrid, **kw):
    m = {"sample": n * 20, "t_s": t, "utime": 0, "seq": n, "v_grid_v": vgrid, "p_w": [200.0] * 3,
         "q_var": [0.0] * 3, "i_inv_rms_a": [4.0] * 3, "v_pcc_rms_v": [50.0] * 3, "freq_hz": 50.0,
         "v_dc_v": 200.0, "mode": 1, "estimator": 0, "gates_enabled": True, "limiting": [False] * 3,
         "faulty": [False] * 3, "p_target_w": [200.0] * 3, "q_target_var": [0.0] * 3,
         "p_applied_w": [200.0] * 3, "q_applied_var": [0.0] * 3, "dropped": 0, "overruns": 0}
    m.update(kw)
    return m


class GridEstimatorTest(unittest.TestCase):
    def feed(self, f_hz, amp=(1.0, 1.0, 1.0), drop=()):
        g = telemetry.GridEstimator(F_NOM, V_NOM)
        for n, t, v in grid_samples(0.0, 0.2, f_hz, amp):
            if n not in drop:
                g.add(t, v)
        return g

    def test_BalancedNominalGridReadsItsRmsAndFrequencyExactly(self):
        g = self.feed(50.0)
        for r in g.rms():
            self.assertAlmostEqual(r, V_NOM, delta=1e-9 * V_NOM)   # 20 samples per period: exact
        self.assertAlmostEqual(g.frequency_hz(), 50.0, delta=1e-9)

    def test_BalancedOffNominalFrequencyIsExactFromTheAngle(self):
        for f in (47.5, 49.5, 51.5):
            self.assertAlmostEqual(self.feed(f).frequency_hz(), f, delta=1e-9)

    def test_UnbalancedFaultAtNominalReadsTheResidualAndFiftyHertz(self):
        g = self.feed(50.0, (0.1, 1.0, 1.0))   # phase a at 0.1 pu: |V-|/|V+| = 0.3/0.7
        self.assertAlmostEqual(g.rms()[0], 0.1 * V_NOM, delta=1e-9 * V_NOM)
        self.assertAlmostEqual(g.frequency_hz(), 50.0, delta=1e-9)  # whole period: no net rotation from V-

    def test_ALostSampleMovesTheRmsByLessThanItsShareOfThePeriod(self):
        # one of N = 20 samples missing, its neighbour weighted twice: the mean square moves by at most the
        # change of v^2 between neighbours (<= w dt of the peak square) over N, i.e. <= 2 w dt / N of the
        # mean square (peak square / 2), so the rms by <= w dt / N = 1.6 % (dropping it would be up to 5 %)
        bound = 2 * math.pi * 50.0 * DT / 20
        for drop in range(180, 200):
            g = self.feed(50.0, drop=(drop,))
            for r in g.rms():
                self.assertLess(abs(r - V_NOM) / V_NOM, bound)

    def test_LostTelemetryRestartsTheEstimatesInsteadOfReadingNonsense(self):
        # 9 ms lost (162 deg at 50 Hz: the angle can no longer be unwrapped): None until a period arrives,
        # then exact again
        g = telemetry.GridEstimator(F_NOM, V_NOM)
        seen = []
        for n, t, v in grid_samples(0.0, 0.2, 50.0):
            if not 100 <= n < 109:
                g.add(t, v)
                seen.append((n, g.frequency_hz(), g.rms()[0]))
        after = [s for s in seen if s[0] >= 109]
        self.assertTrue(all(f is None and r is None for n, f, r in after if n < 109 + 19))
        for n, f, r in after:
            if n >= 109 + 20:
                self.assertAlmostEqual(f, 50.0, delta=1e-9)
                self.assertAlmostEqual(r, V_NOM, delta=1e-9 * V_NOM)

    def test_NoVoltageHasNoFrequency(self):
        self.assertIsNone(self.feed(50.0, (0.0, 0.0, 0.0)).frequency_hz())


class ConsoleViewTest(unittest.TestCase):
    def run_view(self, seconds, view=None, start=0.0):
        v = view or telemetry.ConsoleView(F_NOM, V_NOM, window_s=10.0, bucket_s=0.01)
        for n, t, vg in grid_samples(start, start + seconds, 50.0):
            v.add_telemetry(telem(n, t, vg), now_s=t)
        return v

    def test_TheWindowHoldsOnePointPerBucketOverTenSeconds(self):
        v = self.run_view(15.0)
        h = v.history(15.0)
        self.assertEqual(len(h["points"]["t"]), 1001)  # [t - 10 s, t] at 10 ms buckets
        self.assertGreaterEqual(h["points"]["t"][0], 15.0 - DT - 10.0 - 1e-9)

    def test_AFrameCarriesTheNewPointsOnceAndTheNewestSampleAsLive(self):
        v = self.run_view(1.0)
        f1 = v.frame(1.0)
        self.assertEqual(len(f1["points"]["t"]), 100)
        self.assertEqual(f1["live"]["sample"], 999 * 20)
        self.assertEqual(len(v.frame(1.0)["points"]["t"]), 0)

    def test_ANewControllerSessionClearsThePlotsAndIsLogged(self):
        v = self.run_view(2.0)
        v.frame(2.0)
        v.add_telemetry(telem(0, 0.0, [0.0, 0.0, 0.0]), now_s=3.0)
        f = v.frame(3.0)
        self.assertTrue(f["reset"])
        self.assertEqual(f["session"], 1)
        self.assertEqual(len(v.history(3.0)["points"]["t"]), 1)
        self.assertIn("new controller session", f["events"][-1]["text"])

    @staticmethod
    def page_take(page, pts):
        """What console.js's appendPoints does with the points of a history or a frame: the provisional
        last point it holds is replaced by the next points, points not newer than its last are skipped."""
        n = len(pts["t"])
        if not n:
            return
        if page["provisional"] and page["t"]:
            for k in page:
                if k != "provisional":
                    page[k].pop()
        page["provisional"] = pts["provisional"]
        for j in range(n):
            if page["t"] and pts["t"][j] <= page["t"][-1]:
                continue
            for k in ("t",) + telemetry.SERIES:
                page.setdefault(k, []).append(pts[k][j])

    def test_FramesTakenMidBucketLeaveThePageOnePointPerBucketEqualToTheServers(self):
        # 1 kHz telemetry, frames every 37 ms (mostly mid-bucket); a second page connects after 1.3 s
        v = telemetry.ConsoleView(F_NOM, V_NOM, window_s=10.0, bucket_s=0.01)
        pages = [{"t": [], "provisional": False}]
        for n, t, vg in grid_samples(0.0, 3.0, 50.0):
            v.add_telemetry(telem(n, t, vg, p_w=[float(n)] * 3), now_s=t)
            if n == 1300:
                late = {"t": [], "provisional": False}
                self.page_take(late, v.history(t)["points"])
                pages.append(late)
            if n % 37 == 0:
                f = v.frame(t)
                for page in pages:
                    self.page_take(page, f["points"])
        f = v.frame(3.0)
        for page in pages:
            self.page_take(page, f["points"])
        h = v.history(3.0)["points"]
        self.assertEqual(len(h["t"]), 300)   # 3 s at 10 ms buckets
        for page in pages:
            held = [t for t in page["t"] if t >= pages[-1]["t"][0]]
            self.assertEqual(held, [t for t in h["t"] if t >= pages[-1]["t"][0]])
            buckets = [math.floor(t / 0.01) for t in page["t"]]   # the server's bucket of each point
            self.assertEqual(len(buckets), len(set(buckets)), "a bucket held twice")
            # each bucket's point is its last sample (the next one is in another bucket), P of that sample
            for t, p in zip(page["t"][:-1], page["p"]):
                self.assertNotEqual(math.floor((round(t / DT) + 1) * DT / 0.01), math.floor(t / 0.01))
                self.assertEqual(p[0], round(t / DT))

    def test_TelemetryGoesStaleAfterOneSecondWithoutMessages(self):
        v = self.run_view(1.0)
        self.assertFalse(v.frame(1.5)["live"]["stale"])
        self.assertTrue(v.frame(2.1)["live"]["stale"])

    def test_LostTelemetryIsCountedFromTheSequenceGaps(self):
        v = telemetry.ConsoleView()
        for n in (0, 1, 2, 6, 7):
            v.add_telemetry(telem(n, n * DT, [0.0, 0.0, 0.0]), now_s=0.0)
        self.assertEqual(v.frame(0.0)["telemetry_lost"], 3)

    def test_ATripIsLoggedOnceWithItsCauseValueAndUnit(self):
        v = telemetry.ConsoleView()
        s = {"trip_cause": 1, "trip_phase": 0, "trip_value": 31.5, "trip_limit": 30.0, "trip_sample": 1234,
             "state": 2, "degraded": 2}
        v.add_status("svoc-rt", s, 0.0)
        v.add_status("svoc-rt", s, 0.1)
        f = v.frame(0.2)
        trips = [e for e in f["events"] if e["kind"] == "trip"]
        self.assertEqual(len(trips), 1)
        self.assertIn("overcurrent phase a: value 31.5 A (limit 30 A) at sample 1234", trips[0]["text"])
        self.assertEqual(f["status"]["svoc-rt"]["degraded_names"], ["SCHED_FIFO refused"])

    def test_ARejectedAckNamesTheReason(self):
        v = telemetry.ConsoleView()
        v.add_ack("setpoint", {"seq": 3, "accepted": False, "error": 2, "sample": 10}, 0.0)
        self.assertIn("REJECTED: over rating", v.frame(0.0)["events"][0]["text"])


class CommandsTest(unittest.TestCase):
    P = ["fig11_fault_a_0p1", "lvrt_2ph_25pct_915ms"]

    def test_ASagBecomesSvocFaultArgumentsWithExplicitUnits(self):
        self.assertEqual(commands.build_argv({"cmd": "sag", "phases": "bc", "residual": 0.05, "for_s": 1.5,
                                              "ramp_s": 0.01}, self.P),
                         ["sag", "bc", "0.05pu", "--for=1.5s", "--ramp=0.01s"])

    def test_NegativeValuesCannotBeTakenForOptions(self):
        argv = commands.build_argv({"cmd": "setpoint", "p_w": -600, "q_var": -10}, self.P)
        self.assertEqual(argv, ["setpoint", "--p=-600W", "--q=-10var"])
        self.assertEqual(commands.build_argv({"cmd": "sag", "phases": "a", "residual": 0.5, "jump_deg": -30}, self.P),
                         ["sag", "a", "0.5pu", "--jump=-30deg"])

    def test_OutOfRangeValuesAreLeftToSvocFault(self):
        # the ranges are svoc-fault's: the console forwards 5 pu and svoc-fault refuses it (exit 2)
        self.assertEqual(commands.build_argv({"cmd": "sag", "phases": "a", "residual": 5}, self.P), ["sag", "a", "5pu"])

    def test_MalformedFieldsAreRefusedByName(self):
        bad = [({"cmd": "sag", "phases": "a", "residual": "0.1; rm -rf /"}, "residual"),
               ({"cmd": "sag", "phases": "a", "residual": float("nan")}, "residual"),
               ({"cmd": "sag", "phases": "a", "residual": True}, "residual"),
               ({"cmd": "sag", "phases": "ad", "residual": 0.1}, "phases"),
               ({"cmd": "sag", "phases": "aa", "residual": 0.1}, "phases"),
               ({"cmd": "sag", "phases": "a", "residual": 0.1, "unit": "kV"}, "unit"),
               ({"cmd": "run", "preset": "../../etc/passwd"}, "preset"),
               ({"cmd": "setpoint", "p_phase": [1, 2]}, "p_phase"),
               ({"cmd": "setpoint"}, "p_w"),
               ({"cmd": "keygen"}, "cmd"), ([], "command")]
        for cmd, field in bad:
            with self.assertRaises(commands.CommandError) as e:
                commands.build_argv(cmd, self.P)
            self.assertTrue(str(e.exception).startswith(field), (cmd, str(e.exception)))

    def test_PresetsAreParsedFromSvocFaultList(self):
        out = "paper cases (scenarios/paper):\n  fig11_fault_a_0p1   Phase a\npresets (scenarios/presets):\n  lvrt_x  LVRT\n"
        self.assertEqual(commands.parse_presets(out), ["fig11_fault_a_0p1", "lvrt_x"])

    def test_AConfirmationIsForOneCommandOnceAndExpires(self):
        now = [0.0]
        c = commands.Confirmations(lambda: now[0], ttl_s=60.0)
        a = ["sag", "a", "0.5pu", "--for=1s"]
        n = c.issue(a)
        self.assertFalse(c.redeem(n, ["sag", "a", "0.1pu", "--for=1s"])[0])  # other command: consumed
        n = c.issue(a)
        self.assertTrue(c.redeem(n, a)[0])
        self.assertFalse(c.redeem(n, a)[0])                                   # once
        n = c.issue(a)
        now[0] = 60.5
        ok, why = c.redeem(n, a)
        self.assertFalse(ok)
        self.assertIn("expired", why)


class AccessTest(unittest.TestCase):
    def write(self, text, mode):
        d = tempfile.mkdtemp()
        p = os.path.join(d, "token")
        with open(p, "w") as f:
            f.write(text)
        os.chmod(p, mode)
        return p

    def test_ATokenFileMustBePrivateAndLongEnough(self):
        good = "A" * 40
        self.assertEqual(access.load_token_file(self.write(good + "\n", 0o600)), good)
        with self.assertRaisesRegex(access.AccessError, "0644 are too open"):
            access.load_token_file(self.write(good, 0o644))
        with self.assertRaisesRegex(access.AccessError, "at least 32"):
            access.load_token_file(self.write("short", 0o600))
        with self.assertRaisesRegex(access.AccessError, "not a regular file"):
            access.load_token_file(tempfile.mkdtemp())

    def test_TokensAndOriginsAreCheckedExactly(self):
        t = access.new_token()
        self.assertGreaterEqual(len(t), 43)
        self.assertTrue(access.token_ok(t, t))
        self.assertFalse(access.token_ok(t, t[:-1]))
        self.assertFalse(access.token_ok(t, None))
        self.assertTrue(access.origin_ok("http://127.0.0.1:8765", "127.0.0.1:8765"))
        self.assertFalse(access.origin_ok("http://evil.example", "127.0.0.1:8765"))
        self.assertEqual(access.request_token({"Authorization": "Bearer x"}, {access.COOKIE: "y"}, {}), "x")
        self.assertEqual(access.request_token({}, {access.COOKIE: "y"}, {"token": "z"}), "y")


class RunsTest(unittest.TestCase):
    def test_RunFoldersAreListedWithVerdictsAndOnlyTheirFilesAreServed(self):
        root = tempfile.mkdtemp()
        a = os.path.join(root, "fig11")
        os.makedirs(os.path.join(root, ".staging"))
        os.makedirs(a)
        with open(os.path.join(a, "metrics.json"), "w") as f:
            json.dump({"ok": False, "scenario": "fig11", "controller": "svoc",
                       "verdicts": [{"criterion": "i_rms_max", "window": "fault#1", "phase": "a", "value": 11.0,
                                     "op": "<=", "limit": 10.5, "unit": "A", "ok": False, "judged": True},
                                    {"criterion": "p", "ok": True, "judged": True},
                                    {"criterion": "q", "ok": False, "judged": False}],
                       "trips": [{"cause": "overcurrent", "phase": "a", "t_s": 0.6, "value": 31, "limit": 30}]}, f)
        open(os.path.join(a, "power.png"), "wb").close()
        open(os.path.join(a, "secret.key"), "w").close()
        with open(os.path.join(root, ".staging", "metrics.json"), "w") as f:
            f.write("{}")
        e = os.path.join(root, "env")
        os.makedirs(os.path.join(e, "plots"))
        with open(os.path.join(e, "results.json"), "w") as f:
            json.dump({"counts": {"cases": 3, "failed": 0, "incomplete": 0, "passed": 3}, "matrix": "ci"}, f)
        open(os.path.join(e, "plots", "heat.png"), "wb").close()
        listed = runs.scan([root])
        self.assertEqual(sorted(r["name"] for r in listed), ["env", "fig11"])
        fig = next(r for r in listed if r["name"] == "fig11")
        self.assertEqual((fig["ok"], fig["verdicts"], fig["verdicts_failed"]), (False, 2, 1))
        self.assertIn("i_rms_max fault#1 phase a: 11.0 <= 10.5 A", fig["failures"][0])
        self.assertEqual(len(fig["trips"]), 1)
        self.assertEqual(fig["files"], ["metrics.json", "power.png"])
        env = next(r for r in listed if r["name"] == "env")
        self.assertTrue(env["ok"])
        self.assertEqual(env["files"], ["results.json", "plots/heat.png"])
        self.assertIsNotNone(runs.resolve_file(listed, fig["id"], "power.png"))
        for name in ("secret.key", "../env/results.json", "/etc/passwd"):
            self.assertIsNone(runs.resolve_file(listed, fig["id"], name))



class NamesTest(unittest.TestCase):
    """The console's trip-cause names are svoc-sim's (rt_app/common/names.hpp); a diverging table is refused."""

    def test_the_trip_cause_names_are_svoc_sims_and_a_diverging_table_is_refused(self):
        listed = names.load(SVOC_SIM)
        self.assertEqual(listed["controllers"][0], "svoc")
        self.assertIn("exact", listed["solvers"])
        telemetry.use_names(listed)
        self.assertEqual({k: v[0] for k, v in telemetry.TRIP_CAUSES.items()}, listed["trip_causes"])
        self.assertEqual(telemetry.TRIP_CAUSES[2], ("dc-link undervoltage", "V"))
        extra = {"trip_causes": {**listed["trip_causes"], len(listed["trip_causes"]): "new cause"}}
        with self.assertRaises(ValueError):
            telemetry.use_names(extra)
        fewer = {"trip_causes": {k: v for k, v in listed["trip_causes"].items() if k != 1}}
        with self.assertRaises(ValueError):
            telemetry.use_names(fewer)
        self.assertEqual(telemetry.TRIP_CAUSES[1], ("overcurrent", "A"))  # unchanged by the refused tables
        with self.assertRaises(names.NamesError):
            names.parse("controllers svoc\nsolvers exact\ntrip_cause x overcurrent\n")
        with self.assertRaises(names.NamesError):
            names.load("/nonexistent/svoc-sim")


if __name__ == "__main__":
    unittest.main()


class UdpmParseTest(unittest.TestCase):
    def test_the_project_urls_parse_and_everything_else_is_refused_naming_the_field(self):
        self.assertEqual(udpm.parse_url("udpm://239.255.76.67:7668?ttl=0"), ("239.255.76.67", 7668, 0))
        self.assertEqual(udpm.parse_url("udpm://239.255.76.67:7668?ttl=0&recv_buf_size=16777216"),
                         ("239.255.76.67", 7668, 16777216))
        for bad, field in [("udpm://10.0.0.1:7668", "multicast"), ("udpm://239.255.76.67", "port"),
                           ("udpm://239.255.76.67:0", "port"), ("udpm://239.255.76.67:70000", "port"),
                           ("udpm://239.255.76.67:7668?ttl=0&ttl=1", "ttl"), ("udpm://239.255.76.67:7668?ttl=300", "ttl"),
                           ("udpm://239.255.76.67:7668?recv_buf_size=10", "recv_buf_size"),
                           ("udpm://239.255.76.67:7668?x=1", "'x'"), ("memq://", "udpm")]:
            with self.assertRaises(ValueError, msg=bad) as e:
                udpm.parse_url(bad)
            self.assertIn(field, str(e.exception), bad)

    def test_only_whole_messages_with_a_channel_parse(self):
        head = struct.pack(">II", 0x4C433032, 7)
        self.assertEqual(udpm.parse_datagram(head + b"SVOC_TELEM\0abc"), ("SVOC_TELEM", b"abc"))
        self.assertEqual(udpm.parse_datagram(head + b"SVOC_TELEM\0"), ("SVOC_TELEM", b""))
        self.assertIsNone(udpm.parse_datagram(struct.pack(">II", 0x4C433033, 7) + b"SVOC_TELEM\0abc"))  # fragment
        self.assertIsNone(udpm.parse_datagram(head + b"\0abc"))          # empty channel
        self.assertIsNone(udpm.parse_datagram(head + b"C" * 64 + b"\0"))  # channel name too long
        self.assertIsNone(udpm.parse_datagram(head + b"NO_TERMINATOR"))
        self.assertIsNone(udpm.parse_datagram(b"LC0"))
        self.assertIsNone(udpm.parse_datagram(head + b"\xff\xfe\0x"))   # not ASCII


class ProcStatTest(unittest.TestCase):
    """The load test's CPU accounting over a fake /proc: a tree's utime + stime, every descendant once."""

    def write(self, proc, pid, ppid, ticks, comm="chromium", cmdline=None):
        os.makedirs(os.path.join(proc, str(pid)), exist_ok=True)
        # fields 3.. : state ppid pgrp session tty tpgid flags minflt cminflt majflt cmajflt utime stime ...
        with open(os.path.join(proc, str(pid), "stat"), "w") as f:
            f.write(f"{pid} ({comm}) S {ppid} 1 1 0 -1 0 0 0 0 0 {ticks} {2 * ticks} 0 0 20 0 1 0\n")
        path = os.path.join(proc, str(pid), "cmdline")
        if cmdline is not None or not os.path.exists(path):   # kept when only the times change
            with open(path, "wb") as f:
                f.write(cmdline or b"/usr/lib/chromium/chromium\0")

    def test_parse_stat_takes_the_fields_after_the_last_parenthesis(self):
        self.assertEqual(procstat.parse_stat("42 (a b) c)) R 7 1 1 0 -1 0 0 0 0 0 5 6 0 0\n"), (42, 7, 11))

    def test_a_tree_counts_its_descendants_once_and_a_new_child_from_zero(self):
        with tempfile.TemporaryDirectory() as proc:
            self.write(proc, 10, 1, 100, comm="chromedriver", cmdline=b"/usr/bin/chromedriver\0--port=1\0")
            self.write(proc, 11, 10, 50)                                        # chromium: 150 ticks
            self.write(proc, 12, 11, 20, cmdline=b"/usr/lib/chromium/chromium --type=renderer --lang=en\0")
            self.write(proc, 99, 1, 1000)                                       # not in the tree
            t = procstat.TreeCpu([10], proc=proc)
            t.start()
            self.write(proc, 11, 10, 60)                                        # +30 ticks
            self.write(proc, 12, 11, 25)                                        # +15
            self.write(proc, 13, 12, 4, cmdline=b"x --renderer-client-id=5 --lang=en\0")   # new: all 12
            self.write(proc, 99, 1, 2000)
            kinds = t.lap(by_kind=True)
            tick = 1.0 / procstat.CLK_TCK
            self.assertAlmostEqual(kinds["browser"], 30 * tick)
            self.assertAlmostEqual(kinds["renderer"], (15 + 12) * tick)
            self.assertAlmostEqual(kinds["chromedriver"], 0.0)
            self.assertAlmostEqual(t.lap(), 0.0)                                # the next window starts empty
            self.assertEqual(procstat.children_of(10, procstat.snapshot(proc)), {10, 11, 12, 13})


class LcmCodesTest(unittest.TestCase):
    """The console's names for the status / ack codes cover exactly the consts of lcm_types/*.lcm."""

    @staticmethod
    def consts(cls, prefix):
        return {v for k, v in vars(cls).items() if k.startswith(prefix) and isinstance(v, int)}

    def test_every_code_has_a_console_name(self):
        import sys
        sys.path.insert(0, os.path.join(os.environ["SVOC_BUILD"], "lcm_types", "python"))
        from svoc_lcm import reset_ack_t, setpoint_ack_t, status_t
        self.assertEqual(set(telemetry.TRIP_UNITS), self.consts(status_t, "TRIP_"))
        self.assertEqual(set(telemetry.STATES), self.consts(status_t, "STATE_"))
        self.assertEqual(set(telemetry.CTRL_MODES), self.consts(status_t, "CTRL_MODE_"))
        self.assertEqual(set(telemetry.DEGRADED_BITS), self.consts(status_t, "DEGRADED_"))
        self.assertEqual(set(telemetry.STOP_CAUSES), self.consts(status_t, "STOP_"))
        self.assertEqual(set(telemetry.ACK_ERRORS["setpoint"]), self.consts(setpoint_ack_t, "ERROR_"))
        self.assertEqual(set(telemetry.ACK_ERRORS["reset"]), self.consts(reset_ack_t, "ERROR_"))

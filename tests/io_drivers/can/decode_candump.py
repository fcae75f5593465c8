"""Decode a `candump -l` log with cantools and the project's DBC; check every signal against the
values svoc_can_demo_sender sent (the same formulas).  decode_candump.py DBC LOG EXCHANGES"""
import re
import sys

import cantools

db = cantools.database.load_file(sys.argv[1])
n = int(sys.argv[3])
line_re = re.compile(r"^\((\d+\.\d+)\)\s+(\S+)\s+([0-9A-Fa-f]+)(##?)([0-9A-Fa-f]*)\s*$")
frames = []
for line in open(sys.argv[2]):
    m = line_re.match(line.strip())
    if not m:
        continue
    can_id = int(m.group(3), 16)
    data = m.group(5)
    fd = m.group(4) == "##"
    if fd:
        data = data[1:]  # the first nibble after ## is the CAN FD flags (BRS, ESI)
    frames.append((can_id, fd, bytes.fromhex(data)))

errors = []


def check(cond, what):
    if not cond:
        errors.append(what)


def near(a, b, q):
    return abs(a - b) <= q / 2 + 1e-9


decoded = {}
for can_id, fd, data in frames:
    msg = db.get_message_by_frame_id(can_id)
    check(msg.is_fd == fd, f"{msg.name}: FD flag {fd} in the log, DBC says {msg.is_fd}")
    decoded.setdefault(msg.name, []).append(msg.decode(data, decode_choices=False))

expect_counts = {"MEAS_CURRENT": n, "MEAS_VPCC": n, "MEAS_VGRID": n, "MEAS_STATUS": n, "MEAS_FD": n,
                 "CMD_VREF": n, "CMD_MOD": n, "CMD_VREF_FD": n, "CMD_MOD_FD": n,
                 "CTRL_HEARTBEAT": n, "BOARD_HEARTBEAT": n, "BOARD_FAULT": 1}
for name, cnt in expect_counts.items():
    check(len(decoded.get(name, [])) == cnt, f"{name}: {len(decoded.get(name, []))} frames, expected {cnt}")
if errors:
    print("\n".join(errors))
    sys.exit(1)

for k in range(n):
    rc = k % 16
    sample = 1000 + k
    i = [0.5 * k - 3.0 * p for p in range(3)]
    v = [10.25 * p - k for p in range(3)]
    g = [-20.5 + 1.5 * k + p for p in range(3)]
    oc_b = k % 2
    c = decoded["MEAS_CURRENT"][k]
    for p, ph in enumerate("ABC"):
        check(near(c[f"I_INV_{ph}"], i[p], 0.002), f"I_INV_{ph}[{k}] = {c[f'I_INV_{ph}']} != {i[p]}")
        check(near(decoded["MEAS_VPCC"][k][f"V_PCC_{ph}"], v[p], 0.01), f"V_PCC_{ph}[{k}]")
        check(near(decoded["MEAS_VGRID"][k][f"V_GRID_{ph}"], g[p], 0.01), f"V_GRID_{ph}[{k}]")
        f = decoded["MEAS_FD"][k]
        check(near(f[f"FD_I_INV_{ph}"], i[p], 0.002), f"FD_I_INV_{ph}[{k}]")
        check(near(f[f"FD_V_PCC_{ph}"], v[p], 0.01), f"FD_V_PCC_{ph}[{k}]")
        check(near(f[f"FD_V_GRID_{ph}"], g[p], 0.01), f"FD_V_GRID_{ph}[{k}]")
    check(c["MEAS_CURRENT_SAMPLE_TAG"] == sample % 256 and c["MEAS_CURRENT_RC"] == rc, f"MEAS_CURRENT tag/rc [{k}]")
    s = decoded["MEAS_STATUS"][k]
    check(near(s["V_DC"], 200.0 + k, 0.01), f"V_DC[{k}]")
    check(s["SAMPLE24"] == sample and s["GATES_ENABLED"] == 1 and s["TRIP_OC_B"] == oc_b, f"MEAS_STATUS[{k}] {s}")
    check(s["MEAS_STATUS_RC"] == rc, f"MEAS_STATUS_RC[{k}]")
    f = decoded["MEAS_FD"][k]
    check(f["FD_SAMPLE"] == sample and f["MEAS_FD_RC"] == rc and f["FD_TRIP_OC_B"] == oc_b, f"MEAS_FD[{k}]")
    check(near(f["FD_V_DC"], 200.0 + k, 0.01), f"FD_V_DC[{k}]")
    gate = 1 if k % 3 != 0 else 0
    for name, pre in (("CMD_VREF", ""), ("CMD_VREF_FD", "FD_")):
        d = decoded[name][k]
        check(near(d[f"{pre}V_REF_A"], 1.5 * k, 0.01) and near(d[f"{pre}V_REF_B"], -2.25 * k, 0.01)
              and near(d[f"{pre}V_REF_C"], 50.0, 0.01), f"{name}[{k}] {d}")
        check(d[f"{name}_GATE_ENABLE"] == gate and d[f"{name}_RC"] == rc, f"{name} flags [{k}]")
        check(d[f"{name}_SAMPLE_TAG"] == sample % 256, f"{name} tag [{k}]")
    for name, pre in (("CMD_MOD", ""), ("CMD_MOD_FD", "FD_")):
        d = decoded[name][k]
        check(near(d[f"{pre}M_A"], 0.01 * k, 1e-4) and near(d[f"{pre}M_B"], -0.5, 1e-4)
              and near(d[f"{pre}M_C"], 0.25, 1e-4), f"{name}[{k}] {d}")
    check(decoded["CMD_VREF_FD"][k]["CMD_VREF_FD_SAMPLE"] == sample, f"CMD_VREF_FD_SAMPLE[{k}]")
    for name, pre in (("CTRL_HEARTBEAT", "CTRL_HB_"), ("BOARD_HEARTBEAT", "BOARD_HB_")):
        d = decoded[name][k]
        check(d[f"{pre}STATE"] == 2 and d[f"{pre}PROTO_VERSION"] == 1 and d[f"{pre}UPTIME_MS"] == 10 * k
              and d[f"{pre}RC"] == rc, f"{name}[{k}] {d}")
fault = decoded["BOARD_FAULT"][0]
check(fault["FAULT_CODE"] == 5 and fault["FAULT_TRIP_HB_TIMEOUT"] == 1 and fault["FAULT_TRIP_LATCHED"] == 1
      and fault["FAULT_SAMPLE"] == 4242, f"BOARD_FAULT {fault}")

if errors:
    print(f"{len(errors)} mismatches:\n" + "\n".join(errors[:40]))
    sys.exit(1)
print(f"cantools decoded {len(frames)} frames of the candump log into the expected signals")

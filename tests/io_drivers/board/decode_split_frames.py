"""Decode protocol v2's split frames (split_frames_dump's candump -l file) with cantools and the
project's DBC: every classic group and FD frame must give, signal by signal, the physical value the
codec was given within half an LSB of its scaling, the counter in sequence, and a CRC that this
script recomputes independently (CRC-16/CCITT-FALSE over the data id 0x2000 | first id, little-endian,
and every payload byte except the CRC field).   decode_split_frames.py DBC LOG N"""
import re
import sys

import cantools

db = cantools.database.load_file(sys.argv[1])
n = int(sys.argv[3])
frame_re = re.compile(r"^\((\d+\.\d+)\)\s+(\S+)\s+([0-9A-Fa-f]+)(##?)([0-9A-Fa-f]*)\s*$")
LSB = {"V": 0.01, "A": 0.002, "OMEGA": 0.01, "V_DC": 0.01, "S": 1 / 255}


def lsb_of(field):
    if field in ("OMEGA", "V_DC"):
        return LSB[field]
    if field.startswith("S_"):
        return LSB["S"]
    if field.startswith("A_") or field.startswith("I_INV"):
        return 0.002
    if field.startswith("V_"):
        return 0.01
    return 0  # integers: exact


def crc16(data, crc=0xFFFF):
    for b in data:
        crc ^= b << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) if crc & 0x8000 else crc << 1
            crc &= 0xFFFF
    return crc


errors = []
groups = {"REF": {False: 0, True: 0}, "MEAS": {False: 0, True: 0}}
pending = []
for line in open(sys.argv[2]):
    line = line.strip()
    m = frame_re.match(line)
    if m:
        fd = m.group(4) == "##"
        data = bytes.fromhex(m.group(5)[1:] if fd else m.group(5))
        pending.append((int(m.group(3), 16), fd, data))
        continue
    if not line.startswith("# "):
        continue
    kind, *fields = line[2:].split()
    expect = dict(f.split("=") for f in fields)
    fd = pending[0][1]
    stream = b"".join(d for _, _, d in pending)
    first_id = pending[0][0]
    decoded = {}
    for can_id, is_fd, data in pending:
        msg = db.get_message_by_frame_id(can_id)
        if msg.is_fd != is_fd or msg.length != len(data):
            errors.append(f"{msg.name}: FD {is_fd} / {len(data)} B in the log, DBC says {msg.is_fd} / {msg.length} B")
        prefix = ("SREF_" if kind == "REF" else "SMEAS_") + ("FD_" if fd else "")
        for name, value in msg.decode(data, decode_choices=False).items():
            decoded[name[len(prefix):]] = value
    crc_at = 38 if kind == "REF" else 46
    want_crc = crc16(bytes([first_id & 0xFF, 0x20 | (first_id >> 8)]) + stream[:crc_at] + stream[crc_at + 2:])
    if decoded.get("CRC") != want_crc:
        errors.append(f"{kind} {first_id:#x} #{groups[kind][fd]}: CRC {decoded.get('CRC')} != {want_crc}")
    for field, text in expect.items():
        if field not in decoded:
            errors.append(f"{kind}: signal {field} missing in the DBC decode")
            continue
        want = float(text)
        q = lsb_of(field)
        tol = q / 2 + 1e-6 * max(1.0, abs(want)) if q else 0
        if abs(decoded[field] - want) > tol:
            errors.append(f"{kind} {first_id:#x} #{groups[kind][fd]} {field}: cantools {decoded[field]} != {want} (+-{tol})")
    groups[kind][fd] += 1
    pending = []

for kind in groups:
    for fd in (False, True):
        if groups[kind][fd] != n:
            errors.append(f"{kind} {'FD' if fd else 'classic'}: {groups[kind][fd]} messages decoded, expected {n}")
if errors:
    print("\n".join(errors[:50]))
    print(f"decode_split_frames: FAILED, {len(errors)} mismatches")
    sys.exit(1)
print(f"decode_split_frames: ok, {n} references and {n} measurements per variant decoded by cantools "
      f"to the encoded physical values within half an LSB, CRCs recomputed")

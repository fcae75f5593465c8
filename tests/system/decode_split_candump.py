"""A candump -l log of a split HIL run, decoded with cantools and the project's DBC: every frame's id
is in the DBC with the log's FD flag and length, every decoded signal lies inside the DBC's range
(where it gives one), and every protocol v2 split id of the variant (references and measurements)
was seen.   decode_split_candump.py DBC LOG classic|fd"""
import re
import sys

import cantools

db = cantools.database.load_file(sys.argv[1])
variant = sys.argv[3]
frame_re = re.compile(r"^\((\d+\.\d+)\)\s+(\S+)\s+([0-9A-Fa-f]+)(##?)([0-9A-Fa-f]*)\s*$")
want = {0x148, 0x158} if variant == "fd" else set(range(0x140, 0x145)) | set(range(0x150, 0x156))
seen, errors, n = {}, [], 0
for line in open(sys.argv[2]):
    m = frame_re.match(line.strip())
    if not m:
        continue
    can_id, fd = int(m.group(3), 16), m.group(4) == "##"
    data = bytes.fromhex(m.group(5)[1:] if fd else m.group(5))
    n += 1
    try:
        msg = db.get_message_by_frame_id(can_id)
    except KeyError:
        errors.append(f"id {can_id:#x}: not in the DBC")
        continue
    if msg.is_fd != fd or msg.length != len(data):
        errors.append(f"{msg.name}: FD {fd} / {len(data)} B in the log, DBC {msg.is_fd} / {msg.length} B")
        continue
    values = msg.decode(data, decode_choices=False)
    for sig in msg.signals:
        v = values.get(sig.name)
        if v is None:
            continue
        if (sig.minimum is not None and v < sig.minimum - 1e-9) or (sig.maximum is not None and v > sig.maximum + 1e-9):
            errors.append(f"{msg.name}.{sig.name} = {v} outside [{sig.minimum}, {sig.maximum}]")
    seen[can_id] = seen.get(can_id, 0) + 1
missing = sorted(want - set(seen))
if missing:
    errors.append("split ids never seen: " + ", ".join(f"{i:#x}" for i in missing))
print(f"decode_split_candump: {n} frames, ids " + ", ".join(f"{i:#x} x{c}" for i, c in sorted(seen.items())))
for e in errors[:20]:
    print("decode_split_candump: " + e)
if errors:
    print(f"decode_split_candump: FAILED ({len(errors)} errors)")
    sys.exit(1)
print("decode_split_candump: ok")

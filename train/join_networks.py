#!/usr/bin/python3
"""Join beat network files (.rdnn, format version 1) into one ensemble file
(format version 2; src/beat/learned/network_file.cpp documents both): the
library averages the members' activations.

  train/join_networks.py OUT.rdnn MEMBER.rdnn [MEMBER.rdnn ...]

Each member is checked (magic, version 1, its own checksum) before it is
copied in unchanged; OUT is written to a temporary file and renamed over.
"""
import os
import struct
import sys

MAGIC = b"RDBEATNN"
MAX_MEMBERS = 16


def fnv1a(data):
    h = 1469598103934665603
    for byte in data:
        h = ((h ^ byte) * 1099511628211) & 0xFFFFFFFFFFFFFFFF
    return h


def read_member(path):
    try:
        with open(path, "rb") as f:
            blob = f.read()
    except OSError as e:
        sys.exit(f"join_networks: {path}: {e.strerror}")
    if len(blob) < 24 or blob[:8] != MAGIC:
        sys.exit(f"join_networks: {path}: not a robodance beat network")
    version = struct.unpack("<I", blob[8:12])[0]
    if version != 1:
        sys.exit(f"join_networks: {path}: format version {version}, members must be version 1")
    if fnv1a(blob[:-8]) != struct.unpack("<Q", blob[-8:])[0]:
        sys.exit(f"join_networks: {path}: checksum mismatch (corrupt or truncated file)")
    return blob


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__.strip().splitlines()[3].strip())
    out, paths = sys.argv[1], sys.argv[2:]
    if len(paths) > MAX_MEMBERS:
        sys.exit(f"join_networks: {len(paths)} members, at most {MAX_MEMBERS}")
    members = [read_member(p) for p in paths]
    blob = MAGIC + struct.pack("<II", 2, len(members))
    blob += b"".join(struct.pack("<Q", len(m)) for m in members) + b"".join(members)
    blob += struct.pack("<Q", fnv1a(blob))
    tmp = out + ".tmp"
    with open(tmp, "wb") as f:
        f.write(blob)
    os.replace(tmp, out)


if __name__ == "__main__":
    main()

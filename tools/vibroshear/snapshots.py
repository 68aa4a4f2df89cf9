"""Reads the snapshots of a sweep (extended XYZ trajectories, one per job, under
FILE.h5.snapshots/; results_schema/README.md, "Snapshots"): no plotting here.

    from vibroshear.snapshots import read_snapshot
    snap = read_snapshot("sweep.h5.snapshots/p1_f0.5_A1_r0.xyz", frame=-1)
    snap["pos"], snap["radius"], snap["velo"], snap["masses"], snap["species"]  # roles: grain, top, bottom
    snap["time"], snap["time_requested"], snap["box"], snap["info"]["p"]

ASE reads the same files (ase.io.read(path, index=":", format="extxyz")): masses and
momenta are the names it maps, so atoms.get_masses() and atoms.get_velocities() are the
spheres' (docs/python.md).
"""

import os
import shlex

import numpy as np

__all__ = ["SnapshotError", "read_frames", "read_snapshot", "parse_frame", "parse_comment",
           "parse_properties", "SPECIES_ROLE"]

# Element-like species of the files (sweep/run/snapshot.hpp) and their roles.
SPECIES_ROLE = {"Si": "grain", "Ti": "top", "B": "bottom",
                "grain": "grain", "top": "top", "bottom": "bottom"}
TYPE_WIDTH = {"S": 1, "R": 1, "I": 1, "L": 1}


class SnapshotError(Exception):
    """A file that is not a snapshot trajectory as vibroshear writes it; the message
    says where (line numbers) and what."""


def parse_comment(line):
    try:
        tokens = shlex.split(line)
    except ValueError as exc:
        raise SnapshotError("comment line: %s" % exc)
    info = {}
    for tok in tokens:
        if "=" in tok:
            key, value = tok.split("=", 1)
            info[key.strip()] = value.strip()
    return info


def parse_properties(text):
    """'species:S:1:pos:R:3:...' -> {name: (first column, count, type)}."""
    parts = text.split(":")
    if len(parts) % 3:
        raise SnapshotError("malformed Properties=%s" % text)
    cols, start = {}, 0
    for i in range(0, len(parts), 3):
        name, kind, count = parts[i], parts[i + 1].upper(), parts[i + 2]
        if kind not in TYPE_WIDTH or not count.isdigit():
            raise SnapshotError("malformed Properties=%s" % text)
        cols[name] = (start, int(count), kind)
        start += int(count)
    return cols, start


def read_frames(path):
    """Every frame of an extended XYZ file: a list of (count, comment, body lines)."""
    if not os.path.exists(path):
        raise SnapshotError("no such file")
    with open(path, "r", encoding="utf-8", errors="replace") as fh:
        lines = fh.read().splitlines()
    if len(lines) < 2:
        raise SnapshotError("too short for an extended XYZ file")
    frames, i = [], 0
    while i < len(lines):
        if not lines[i].strip():
            i += 1
            continue
        try:
            n = int(lines[i].strip())
        except ValueError:
            raise SnapshotError("line %d must be the number of spheres, found %r" % (i + 1, lines[i][:40]))
        if i + 1 >= len(lines):
            raise SnapshotError("line %d: a frame without its comment line" % (i + 1))
        body = lines[i + 2:i + 2 + n]
        if len(body) < n:
            raise SnapshotError("line %d announces %d spheres, the file holds %d" % (i + 1, n, len(body)))
        frames.append((n, lines[i + 1], body, i + 3))
        i += 2 + n
    return frames


def read_snapshot(path, frame=-1):
    frames = read_frames(path)
    try:
        chosen = frames[frame]
    except IndexError:
        raise SnapshotError("no frame %d (the file has %d)" % (frame, len(frames)))
    return parse_frame(chosen, len(frames))


def parse_frame(frame, count):
    """One frame of read_frames as arrays: species (roles), pos, radius, velo and masses
    (None when the file has none), box (Lx, Ly, Lz or None), the comment's key=value
    pairs (info), the file's number of frames (frames), and the frame's time (Time: the
    production time of the step it was taken at) and time_requested (Time_requested: the
    output.snapshots entry; None in files from before it was written)."""
    n, comment, body, first_line = frame
    info = parse_comment(comment)
    cols, width = parse_properties(info.get("Properties", "species:S:1:pos:R:3"))
    for need in ("species", "pos"):
        if need not in cols:
            raise SnapshotError("Properties lacks %r" % need)
    species = np.empty(n, dtype=object)
    pos = np.empty((n, 3))
    radius = np.full(n, 0.5)
    s0 = cols["species"][0]
    p0 = cols["pos"][0]
    r0 = cols["radius"][0] if "radius" in cols else None
    v0 = cols["velo"][0] if "velo" in cols else None
    velo = np.empty((n, 3)) if v0 is not None else None
    m0 = cols["masses"][0] if "masses" in cols else None
    masses = np.empty(n) if m0 is not None else None
    for i, ln in enumerate(body):
        fields = ln.split()
        if len(fields) < width:
            raise SnapshotError("line %d: %d columns, Properties needs %d"
                                % (first_line + i, len(fields), width))
        species[i] = fields[s0]
        try:
            pos[i] = [float(v) for v in fields[p0:p0 + 3]]
            if r0 is not None:
                radius[i] = float(fields[r0])
            if v0 is not None:
                velo[i] = [float(v) for v in fields[v0:v0 + 3]]
            if m0 is not None:
                masses[i] = float(fields[m0])
        except ValueError:
            raise SnapshotError("line %d: not a number" % (first_line + i))
    unknown = sorted(set(species) - set(SPECIES_ROLE))
    if unknown:
        raise SnapshotError("unknown species %s (expected Si, B, Ti, or grain, top, bottom)"
                            % ", ".join(map(repr, unknown)))
    species = np.array([SPECIES_ROLE[s] for s in species], dtype=object)
    if not np.all(np.isfinite(pos)) or not np.all(np.isfinite(radius) & (radius > 0)):
        raise SnapshotError("non-finite position or non-positive radius")
    if velo is not None and not np.all(np.isfinite(velo)):
        raise SnapshotError("non-finite velocity")
    if masses is not None and not np.all(np.isfinite(masses) & (masses > 0)):
        raise SnapshotError("non-finite or non-positive mass")
    times = {}
    for key, name in (("Time", "time"), ("Time_requested", "time_requested")):
        if key in info:
            try:
                times[name] = float(info[key])
            except ValueError:
                raise SnapshotError("%s=%r is not a number" % (key, info[key]))
    box = None
    if "Lattice" in info:
        try:
            lat = [float(v) for v in info["Lattice"].split()]
        except ValueError:
            raise SnapshotError("malformed Lattice")
        if len(lat) != 9:
            raise SnapshotError("Lattice needs 9 numbers")
        box = (lat[0], lat[4], lat[8])
    return dict(species=species, pos=pos, radius=radius, velo=velo, masses=masses, box=box, info=info,
                frames=count, time=times.get("time"), time_requested=times.get("time_requested"))

"""A run folder ROOT/runs/<job id>, as the program writes it:

  manifest.json, status.json, log.txt
  snapshots/particles_<k>.h5, particles.xdmf   (k: 6 digits, so name order is index order)
  snapshots/gas_<k>.h5, gas.xdmf
  checkpoints/ckpt_<step>.h5                   (step: 12 digits)
  ../../catalog.sqlite                         (the root's catalogue)

Every HDF5 file of a pass is opened once: RunFolder.read(paths, reader) opens each, takes its
time_s attribute and, where the tool wants that time, hands the open file to the reader, which
takes what the tool needs (a few datasets, a sum, a profile); nothing is read twice and nothing
is kept but what the reader returns, so a pass over the snapshots of a large bed holds one
snapshot at a time. The manifest and the status are read once and kept."""
import glob
import json
import os
import re
from typing import NamedTuple


class RunError(Exception):
    """A run folder that lacks what a tool needs."""


class Record(NamedTuple):
    """One HDF5 file of a pass: its time_s attribute, its path, what the reader took from it."""
    time_s: float
    path: str
    value: object


def datasets(*names):
    """A reader that takes the named datasets whole ({name: array})."""
    def read(h):
        return {n: h[n][:] for n in names}
    return read


class Pass:
    """The files of one pass, in the order given, each opened once when iterated (h5py, read
    only): a file for which keep(time_s, path) is false is closed unread (keep is asked as the
    pass reaches the file, so it may depend on what the pass has read before); one that raises
    one of `errors` (opening it, its time, the reader) is left out and counted in `skipped`.
    Without require_time a file without a time_s attribute has the time nan."""

    def __init__(self, paths, reader, keep=None, errors=(), require_time=True):
        self.require_time = require_time
        self.paths = list(paths)
        self.reader = reader
        self.keep = keep
        self.errors = tuple(errors)
        self.skipped = 0

    def __iter__(self):
        import h5py
        for p in self.paths:
            try:
                with h5py.File(p, "r") as h:
                    t = float(h.attrs["time_s"]) if self.require_time or "time_s" in h.attrs else float("nan")
                    if self.keep is not None and not self.keep(t, p):
                        continue
                    value = self.reader(h) if self.reader is not None else None
            except self.errors:
                self.skipped += 1
                continue
            yield Record(t, p, value)


class RunFolder:
    """ROOT/runs/<job id> (the module's header lists what it holds)."""

    def __init__(self, path):
        self.path = os.path.abspath(path)
        self.folder_name = os.path.basename(self.path)
        self.root = os.path.dirname(os.path.dirname(self.path))
        self._manifest = None
        self._status = None

    @classmethod
    def of(cls, root, job_id):
        return cls(os.path.join(root, "runs", job_id))

    def file(self, *parts):
        return os.path.join(self.path, *parts)

    # -- the JSON files, each read once

    @property
    def manifest(self):
        """manifest.json (OSError, ValueError as json.load raises them)."""
        if self._manifest is None:
            with open(self.file("manifest.json")) as fh:
                self._manifest = json.load(fh)
        return self._manifest

    @property
    def status(self):
        """status.json (OSError, ValueError as json.load raises them)."""
        if self._status is None:
            with open(self.file("status.json")) as fh:
                self._status = json.load(fh)
        return self._status

    def state(self):
        """status.json's state, None without a readable status."""
        try:
            return self.status.get("state")
        except (OSError, ValueError):
            return None

    def log_lines(self):
        """The lines of log.txt, None without one."""
        path = self.file("log.txt")
        if not os.path.exists(path):
            return None
        with open(path, errors="replace") as fh:
            return fh.readlines()

    # -- the catalogue

    @property
    def catalogue_path(self):
        return os.path.join(self.root, "catalog.sqlite")

    def catalogue(self):
        """The root's Catalogue (one read transaction), None without a catalogue file."""
        from .catalogue import Catalogue
        if not os.path.exists(self.catalogue_path):
            return None
        return Catalogue(self.root)

    # -- the HDF5 files

    def files(self, pattern):
        """The paths under the run folder that match pattern (glob), in name order."""
        return sorted(glob.glob(os.path.join(self.path, pattern)))

    def particle_files(self):
        return self.files(os.path.join("snapshots", "particles_*.h5"))

    def gas_files(self):
        return self.files(os.path.join("snapshots", "gas_*.h5"))

    def checkpoint_files(self, pattern="ckpt_*.h5"):
        return self.files(os.path.join("checkpoints", pattern))

    def particle_index(self):
        """[(time_s, path)] of the particle snapshots in time order: the files particles.xdmf
        names (once each, those that exist) with the times it gives them (the program writes
        each file's time_s there with 17 digits: the same double), no HDF5 file opened; without
        an index that names an existing file, every snapshots/particles_<k>.h5 with the time of
        its time_s attribute (each opened once; one that cannot be read is left out)."""
        snap = self.file("snapshots")
        xdmf = os.path.join(snap, "particles.xdmf")
        entries, seen = [], set()
        if os.path.exists(xdmf):
            with open(xdmf, errors="replace") as fh:
                text = fh.read()
            for grid in re.findall(r"<Grid Name=\"particles_\d+\"[^>]*>(.*?)</Grid>", text, re.S):
                name = re.search(r"(particles_\d+\.h5):/position_m", grid)
                time = re.search(r"<Time Value=\"([^\"]+)\"", grid)
                if not name or not time or name.group(1) in seen:
                    continue
                seen.add(name.group(1))
                path = os.path.join(snap, name.group(1))
                if os.path.exists(path):
                    entries.append((float(time.group(1)), path))
        if not entries:
            entries = [(r.time_s, r.path) for r in
                       self.read(self.particle_files(), None, errors=(OSError, KeyError))]
        entries.sort()
        return entries

    def read(self, paths, reader, keep=None, errors=(), require_time=True):
        """A Pass over paths: each file opened once, the reader given the open file where
        keep(time_s, path) holds (every file without keep)."""
        return Pass(paths, reader, keep, errors, require_time)

    def read_one(self, path, reader, require_time=True):
        """The Record of one file (opened once)."""
        return next(iter(Pass([path], reader, require_time=require_time)))

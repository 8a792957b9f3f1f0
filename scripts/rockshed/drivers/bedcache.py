"""The cache of settled soil beds (ROCKSHED_BED_CACHE, default <repo>/cache/beds).

A bed is built once per key (params.bed_key: everything that defines the
soil) by inputs/bed.lmp and reused by every later case on that soil:

- one lock file per key (KEY.lock): parallel cases on a new soil wait for one
  build, then reuse it;
- a bed is built in a private folder (.build.KEY.PID) and moved in whole,
  so that a build cut short is never cached (the next build of the key
  removes what a builder killed outright left);
- a cached bed is checked before each reuse (check_bed: bed.json written
  for this key, size and checksum of bed.restart); an unusable one is moved
  to failed/KEY and built again.
"""

import datetime
import errno
import hashlib
import json
import os
import shutil
import time
from pathlib import Path

import numpy as np

from .. import params as P
from ..paths import REPO_ROOT
from ..seed_study import SEED_SOLID_FRACTION, SEED_SPHERES
from . import process
from .folders import Lock, disk_full, low_on_space, os_error_text


def cache_folder():
    return Path(os.environ.get("ROCKSHED_BED_CACHE") or REPO_ROOT / "cache" / "beds")


class BedNotSettled(ValueError):
    """A bed whose statistics are not those of a settled bed (unsettled)."""


class BedFailed(Exception):
    """The bed could not be built (the message says why; .log: its screen)."""

    def __init__(self, reason, log=None):
        super().__init__(reason)
        self.log = log


# ---------------------------------------------------------------- the check of a cached bed

def file_sha256(path):
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def check_bed(bed, key):
    """None if the cached bed folder BED is usable for KEY, else why not:
    bed.json must be the JSON written for this key, and bed.restart must have
    the size and checksum it recorded (a bed cut short by a full disk or a
    killed copy must never be reused)."""
    bed = Path(bed)
    meta, restart = bed / "bed.json", bed / "bed.restart"
    if not meta.is_file() or not restart.is_file():
        return "bed.json or bed.restart is missing"
    try:
        info = json.loads(meta.read_text())
    except (ValueError, UnicodeDecodeError) as e:
        return f"bed.json is not valid JSON ({e})"
    if not isinstance(info, dict) or not isinstance(info.get("stats"), dict):
        return "bed.json has no bed statistics"
    if info.get("key") != key:
        return f"bed.json is for key {info.get('key')!r}, not {key}"
    why = unsettled(info["stats"])
    if why:
        return why
    rec = info.get("restart")
    if not isinstance(rec, dict) or "sha256" not in rec or "bytes" not in rec:
        return "bed.json records no checksum of bed.restart (a bed cached by an older version)"
    size = restart.stat().st_size
    if size != rec["bytes"]:
        return f"bed.restart has {size} bytes, bed.json recorded {rec['bytes']} (truncated?)"
    if file_sha256(restart) != rec["sha256"]:
        return "bed.restart does not match the checksum recorded in bed.json"
    return None


def unsettled(stats, values=None):
    """Why the statistics STATS of a built bed are not those of a settled
    bed (None if they are): no spheres, a slab load over weight that is not
    a number (an empty or unweighed soil group), or, given the case's
    VALUES, one outside settle_f. A bed that is not settled is never cached."""
    n = stats.get("particles")
    if not isinstance(n, int) or n < 1:
        return f"the bed holds no spheres (particles {n!r}): it did not settle"
    ratio = stats.get("slab_load_over_weight")
    if "slab_load_over_weight" in stats or values is not None:
        if not isinstance(ratio, (int, float)) or not np.isfinite(ratio):
            return (f"the slab load over the soil's weight is {ratio!r}, not a number: the bed did not "
                    "settle (settle_v / settle_f)")
        if values is not None and abs(ratio - 1.0) > values["settle_f"] * (1 + 1e-6) + 1e-12:
            return (f"the slab load over the soil's weight is {ratio:.6g}, off 1 by more than settle_f = "
                    f"{values['settle_f']:g}: the bed did not settle")
    return None


# ---------------------------------------------------------------- statistics of a built bed

def read_dump(path):
    """(timestep, column names, rows as a 2D array) of the first snapshot of
    a LIGGGHTS dump custom text file."""
    lines = Path(path).read_text().splitlines()
    step = int(lines[lines.index("ITEM: TIMESTEP") + 1].split()[0])
    k = next(i for i, s in enumerate(lines) if s.startswith("ITEM: NUMBER OF ATOMS"))
    n = int(lines[k + 1].split()[0])
    k = next(i for i, s in enumerate(lines) if s.startswith("ITEM: ATOMS"))
    names = lines[k].split()[2:]
    rows = np.array([[float(t) for t in s.split()] for s in lines[k + 1:k + 1 + n]])
    return step, names, rows


def read_keyvalues(path):
    out = {}
    for line in Path(path).read_text().splitlines():
        parts = line.split(None, 1)
        if len(parts) == 2:
            out[parts[0]] = parts[1].strip()
    return out


def number(text):
    """An int or float of TEXT as LIGGGHTS printed it; TEXT itself if it is none."""
    try:
        v = float(text)
    except (TypeError, ValueError):
        return text
    if not np.isfinite(v):
        return v
    return int(v) if v == int(v) and abs(v) < 2**53 and "." not in text and "e" not in text.lower() else v


def bed_statistics(atoms_path, L, thickness, r_max):
    """Counts, mass and packing of a settled bed, measured from the spheres.

    Surface level: the horizontally averaged solid fraction phi(z) (exact
    sphere cross-sections, 1 mm bins) falls, near the top, to half of its
    mean phi_ref over the middle of the bed (0.3..0.7 of the thickness); a
    sharp surface there holds the same solid as the rough one. Also given:
    the mean over square cells (side 2 r_max) of the highest sphere top.
    """
    step, names, d = read_dump(atoms_path)
    col = {n: d[:, i] for i, n in enumerate(names)}
    r, z, x, y, m = col["radius"], col["z"], col["x"], col["y"], col["mass"]
    top = float((z + r).max())
    dz = 1e-3
    zs = np.arange(0.0, top + dz, dz) + 0.5 * dz
    area = np.zeros_like(zs)
    for zc, rc in zip(z, r):
        lo, hi = np.searchsorted(zs, [zc - rc, zc + rc])
        seg = zs[lo:hi]
        area[lo:hi] += np.pi * np.clip(rc * rc - (seg - zc) ** 2, 0.0, None)
    phi = area / (L * L)
    mid = (zs > 0.3 * thickness) & (zs < 0.7 * thickness)
    phi_ref = float(phi[mid].mean())
    # first level from the top down where phi reaches half of phi_ref
    above = np.nonzero(phi >= 0.5 * phi_ref)[0]
    k = int(above[-1])
    if k + 1 < len(zs):
        # interpolate between bin k (>= half) and k+1 (< half)
        f0, f1 = phi[k], phi[k + 1]
        surface = float(zs[k] + dz * (f0 - 0.5 * phi_ref) / (f0 - f1)) if f0 != f1 else float(zs[k])
    else:
        surface = float(zs[k])
    cell = 2.0 * r_max
    nc = max(1, int(round(L / cell)))
    ix = np.clip(((x + 0.5 * L) / L * nc).astype(int), 0, nc - 1)
    iy = np.clip(((y + 0.5 * L) / L * nc).astype(int), 0, nc - 1)
    tops = np.full((nc, nc), np.nan)
    for i, j, t in zip(ix, iy, z + r):
        if not (tops[i, j] >= t):
            tops[i, j] = t
    volume = float((4.0 / 3.0 * np.pi * r ** 3).sum())
    radii, counts = np.unique(np.round(r, 9), return_counts=True)
    return {
        "particles": int(len(r)),
        "soil_mass_kg": float(m.sum()),
        "solid_volume_m3": volume,
        "surface_z_m": surface,
        "surface_definition": "height where the horizontally averaged solid fraction falls to half its mean over 0.3-0.7 of the thickness",
        "top_envelope_mean_m": float(np.nanmean(tops)),
        "top_envelope_cell_m": cell,
        "highest_point_m": top,
        "solid_fraction_mid": phi_ref,
        "solid_fraction_overall": volume / (L * L * surface),
        "solid_fraction_at_thickness": volume / (L * L * thickness),
        "size_classes": [{"radius_m": float(a), "count": int(c)} for a, c in zip(radii, counts)],
        "step": step,
    }


def write_bed_json(folder, key, values, ranks, wall_time, lig_version):
    """FOLDER/bed.json of a bed that inputs/bed.lmp built in FOLDER; the
    one-line description of the bed."""
    d = Path(folder)
    stats = bed_statistics(d / "bed_atoms.txt", values["L"], values["thickness"], values["r_max"])
    tok = read_keyvalues(d / "bed_summary.txt").get("ROCKSHED-BED:", "").split()
    kv = {tok[i]: number(tok[i + 1]) for i in range(0, len(tok) - 1)
          if tok[i] in ("particles", "mass", "weight", "slab", "step", "dt")}
    stats["weight_N"] = kv.get("weight")
    stats["slab_load_at_rest_N"] = kv.get("slab")
    weight, slab = (kv.get(k) for k in ("weight", "slab"))
    if all(isinstance(x, (int, float)) for x in (weight, slab)):
        stats["slab_load_over_weight"] = slab / weight if weight else float("nan")
    else:
        stats["slab_load_over_weight"] = float("nan")
    why = unsettled(stats, values)
    if why:
        raise BedNotSettled(why)
    stats["dt_s"] = kv.get("dt")
    bed = {
        "key": key,
        "parameters": P.bed_parameters(values),
        "stats": stats,
        "np": ranks,
        "wall_time_s": wall_time,
        "liggghts_version": lig_version,
        "built": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        # checked before every reuse (check_bed): a cut-short restart is never reused
        "restart": {"bytes": (d / "bed.restart").stat().st_size, "sha256": file_sha256(d / "bed.restart")},
    }
    (d / "bed.json").write_text(json.dumps(bed, indent=2) + "\n")
    s = stats
    return (f"bed: {s['particles']} spheres (seed study: {SEED_SPHERES}), surface at {s['surface_z_m']:.4f} m, "
            f"solid fraction {s['solid_fraction_overall']:.3f} (seed: {SEED_SOLID_FRACTION} at {SEED_SPHERES} "
            f"in 0.5 m), slab load / weight at rest {s.get('slab_load_over_weight', float('nan')):.5f}")


# ---------------------------------------------------------------- reuse or build

def _set_aside(cache, key, folder):
    """Move FOLDER to CACHE/failed/KEY (the last one kept), for a look. On a
    disk too full even for that (a folder needs a block), FOLDER is
    removed instead and FOLDER is returned: nothing of a build is left."""
    failed = cache / "failed" / key
    try:
        failed.parent.mkdir(exist_ok=True)
        shutil.rmtree(failed, ignore_errors=True)
        shutil.move(str(folder), str(failed))
    except OSError:
        shutil.rmtree(folder, ignore_errors=True)
        return Path(folder)
    return failed


class SettledBed:
    """The settled bed of one case: found in the cache, or built into it.

    STAGE(text) is told what the case is doing (for the FAILED of an
    interrupt); SAY(text) gets the progress lines; WARN(text) the warnings.
    After `obtain`, .folder is the bed's folder, .reused whether it was
    cached, .wall_time the seconds its build took (0 when reused)."""

    def __init__(self, cache, key, values, deck_vars, ranks, lig_version, say, warn, stage):
        self.cache, self.key, self.values, self.deck_vars = Path(cache), key, values, deck_vars
        self.ranks, self.lig_version = ranks, lig_version
        self.say, self.warn, self.stage = say, warn, stage
        self.building = None          # the private build folder while a build runs
        self.folder = self.cache / key
        self.reused = True
        self.wall_time = 0.0

    def obtain(self):
        self.stage("preparing the bed cache")
        try:
            self.cache.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise BedFailed(f"cannot create the bed cache {self.cache} (ROCKSHED_BED_CACHE): {e.strerror}")
        self.cache = self.cache.resolve()
        self.folder = self.cache / self.key
        try:
            lock = Lock(self.cache / f"{self.key}.lock")
        except OSError as e:
            raise BedFailed(f"cannot open the lock {self.cache / self.key}.lock (ROCKSHED_BED_CACHE): {e.strerror}")
        try:
            if not lock.try_acquire():
                self.stage("waiting for another case to build the bed")
                self.say(f"bed {self.key} is being built by another case; waiting")
                lock.acquire()
            why = check_bed(self.folder, self.key) if self.folder.exists() else None
            if self.folder.exists() and why is None:
                self.say(f"reusing the settled bed {self.folder}")
                return self
            if why is not None:
                aside = _set_aside(self.cache, self.key, self.folder)
                self.warn(f"the cached bed {self.folder} is unusable ({why}); moved to {aside}, building it again")
            self._build()
            return self
        finally:
            lock.release()

    def _build(self):
        """The build; a full disk (or any other error of the system) while
        it runs is said as such, and its build folder removed: a
        .build.KEY.PID is never left in the cache."""
        self.reused = False
        # Builds run under the key's lock, which we hold: another
        # .build.KEY.* is what a builder killed outright (KILL, power) left
        for stale in self.cache.glob(f".build.{self.key}.*"):
            shutil.rmtree(stale, ignore_errors=True)
            self.warn(f"removed {stale}, the unfinished build of a case that died while building this bed")
        tmp = self.cache / f".build.{self.key}.{os.getpid()}"
        self.building = tmp
        try:
            self._build_in(tmp)
        except OSError as e:
            self.discard_build()
            if disk_full(e):
                raise BedFailed(f"bed build failed: {e.strerror} in the bed cache {self.cache} "
                                f"(ROCKSHED_BED_CACHE; writing {e.filename or 'the bed'}); the bed being built was "
                                "removed, nothing was cached; free space there (or set ROCKSHED_BED_CACHE to "
                                "another disk) and run the same command again") from None
            raise BedFailed(f"bed build failed: {os_error_text(e)}; the bed being built was removed, nothing "
                            "was cached") from None
        except BedFailed:
            self.discard_build()
            raise

    def _build_in(self, tmp):
        shutil.rmtree(tmp, ignore_errors=True)
        tmp.mkdir()
        self.say(f"building the settled bed {self.key} (np={self.ranks})")
        self.stage("building the settled bed")
        inputs = str(P.INPUTS)
        t0 = time.monotonic()
        status = process.run_liggghts(self.ranks, tmp / "screen.bed.txt",
                                      ["-in", f"{inputs}/bed.lmp", "-var", "inputs", inputs, "-var", "out", str(tmp),
                                       *self.deck_vars, "-log", str(tmp / "log.bed.lammps")], cwd=tmp)
        if status != 0:
            reason = process.failure_reason(tmp / "screen.bed.txt", status)
            if low_on_space(tmp) and "No space left" not in reason:
                reason = f"No space left on device ({self.cache}) ({reason})"
            aside = _set_aside(self.cache, self.key, tmp)
            self.building = None
            raise BedFailed(f"bed build failed: {reason}", aside / "screen.bed.txt")
        self.wall_time = time.monotonic() - t0
        try:
            line = write_bed_json(tmp, self.key, self.values, self.ranks, round(self.wall_time, 3),
                                  self.lig_version)
        except BedNotSettled as e:
            aside = _set_aside(self.cache, self.key, tmp)
            self.building = None
            hint = ""
            if "no spheres" in str(e):
                v = self.values
                hint = (f" (the pour: thickness = {v['thickness']:g} m against the spheres' r_min = {v['r_min']:g} "
                        f"m, fill_factor = {v['fill_factor']:g}, fill_fraction = {v['fill_fraction']:g}; "
                        "see the ROCKSHED-POURED and ROCKSHED-TRIMMED lines of screen.bed.txt)")
            raise BedFailed(f"bed build failed: {e}{hint}; not cached (moved to {aside})", aside / "screen.bed.txt")
        except OSError:
            raise                   # said by _build, the folder removed
        except (ValueError, KeyError, IndexError, StopIteration) as e:
            # LIGGGHTS does not check its writes: a full disk leaves truncated files
            if low_on_space(tmp):
                raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), f"LIGGGHTS' files, truncated: {e}") from None
            aside = _set_aside(self.cache, self.key, tmp)
            self.building = None
            raise BedFailed(f"bed statistics failed ({e}); not cached (moved to {aside})",
                            aside / "screen.bed.txt")
        self.say(line)
        shutil.rmtree(self.folder, ignore_errors=True)
        try:
            os.rename(tmp, self.folder)
        except OSError as e:
            raise BedFailed(f"cannot move the bed into the cache ({tmp} -> {self.folder}): {e.strerror}")
        self.building = None

    def discard_build(self):
        """After an interrupt: a bed being built is never cached."""
        if self.building is not None:
            shutil.rmtree(self.building, ignore_errors=True)
            self.building = None
            return True
        return False


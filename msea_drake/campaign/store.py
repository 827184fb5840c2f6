"""A campaign's finished samples on disk, written as they complete, for ``--resume``.

Layout of the output folder::

    campaign.json          what defines the results (scene, seed, duration,
                           controllers, spread, base scenario) and --samples
    parts/part_NNNNNN.json finished samples: [{"sample": i, "seed": s,
                           "records": [...]}, ...], one file per batch

A batch is written when at least ``flush_s`` seconds passed since the last
one (or ``flush_samples`` samples are waiting), and at the end, also after
Ctrl-C, SIGTERM or a lost scheduler. Every file is written atomically (a
temporary file in the same folder, flushed to disk, then renamed over the
name), so a crash leaves the previous state or the new one, never half a
file; a process killed outright loses at most the last ``flush_s`` seconds.
The records are stored as JSON, which gives back every float, int, bool,
None and string exactly, so a resumed campaign's results.parquet equals an
uninterrupted run's (up to ``wall_time_s``, a measurement).

``--resume`` reads the folder: the parts give the finished samples (their
seeds are checked against the samples drawn now), and the campaign runs only
the others. A folder from other arguments is refused, naming the first
argument that differs (:data:`IDENTITY`); ``--samples`` may differ (a larger
N extends the campaign, since sample i depends only on the seed and i).
"""

import hashlib
import json
import os
import time
from pathlib import Path

#: The manifest's file name.
MANIFEST = "campaign.json"
#: The folder of the finished samples.
PARTS = "parts"
#: Version of the layout.
FORMAT = 1
#: Manifest keys that must agree on --resume, with the argument each comes from.
IDENTITY = (
    ("scene", "--scene"),
    ("seed", "--seed"),
    ("duration_s", "--duration"),
    ("controllers", "--controllers"),
    ("spread", "--vary"),
    ("scenario_sha256", "--scenario"),
)


class StoreError(ValueError):
    """An output folder that cannot be used (the message is one line)."""


def scenario_fingerprint(scenario) -> str:
    """SHA-256 of the scenario's repr (dataclasses of numbers and strings)."""
    return hashlib.sha256(repr(scenario).encode()).hexdigest()


def manifest_for(scene: str, seed: int, duration_s, controllers, spread_data, base, samples):
    """The manifest of a campaign (see the module docstring)."""
    return {
        "format": FORMAT,
        "scene": scene,
        "seed": int(seed),
        "duration_s": duration_s,
        "controllers": list(controllers),
        "spread": json.loads(json.dumps(spread_data)),
        "scenario_sha256": scenario_fingerprint(base),
        "samples": int(samples),
    }


def write_atomically(path: Path, write) -> Path:
    """Calls ``write(temporary_path)``, then renames the file over ``path``."""
    path = Path(path)
    temporary = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        write(temporary)
        with open(temporary, "rb+") as handle:
            os.fsync(handle.fileno())
        os.replace(temporary, path)
    finally:
        if temporary.exists():
            temporary.unlink()
    return path


def write_text_atomically(path: Path, text: str) -> Path:
    """``path`` holds ``text``, whole or not at all."""
    return write_atomically(path, lambda temporary: Path(temporary).write_text(text))


class ResultStore:
    """The finished samples of one campaign's output folder.

    Args:
        out_dir: the campaign's ``--out``.
        manifest: this campaign's manifest (``manifest_for``).
        resume: continue the campaign stored there (``--resume``); otherwise
            start afresh (refused while the folder holds an unfinished one).
        flush_s: write a batch at most this often (s).
        flush_samples: or as soon as this many samples wait.

    Raises:
        StoreError: naming the argument that differs from the stored
            campaign, or why the folder cannot be resumed or reused.
    """

    def __init__(
        self,
        out_dir: Path,
        manifest: dict,
        *,
        resume: bool = False,
        flush_s: float = 2.0,
        flush_samples: int = 200,
    ):
        self.out_dir = Path(out_dir)
        self.parts_dir = self.out_dir / PARTS
        self.flush_s = float(flush_s)
        self.flush_samples = int(flush_samples)
        self.done: dict[int, list] = {}
        self._seeds: dict[int, int] = {}
        self._buffer: list = []
        self._last_flush = time.monotonic()
        stored = self._read_manifest()
        if resume:
            if stored is None:
                raise StoreError(
                    f"--resume: {self.out_dir} holds no campaign to resume (no {MANIFEST})"
                )
            self._check_same(stored, manifest)
            self._read_parts()
        else:
            if stored is not None:
                finished = self._count_parts()
                if finished < stored.get("samples", 0):
                    raise StoreError(
                        f"--out {self.out_dir} holds an unfinished campaign ({finished} of "
                        f"{stored.get('samples')} samples): add --resume to continue it, or "
                        "choose another --out"
                    )
            self._clear_parts()
        self.parts_dir.mkdir(parents=True, exist_ok=True)
        write_text_atomically(self.out_dir / MANIFEST, json.dumps(manifest, indent=2) + "\n")
        self._next_part = 1 + max(self._part_numbers(), default=0)

    def _read_manifest(self):
        path = self.out_dir / MANIFEST
        if not path.exists():
            return None
        try:
            return json.loads(path.read_text())
        except (OSError, ValueError) as error:
            raise StoreError(f"{path} is unreadable ({error}): choose another --out") from None

    @staticmethod
    def _check_same(stored: dict, manifest: dict) -> None:
        if stored.get("format") != FORMAT:
            raise StoreError(
                f"--resume: the stored campaign has layout {stored.get('format')!r}, this "
                f"version writes {FORMAT}"
            )
        for key, option in IDENTITY:
            if stored.get(key) != manifest.get(key):
                shown = (
                    "a different base scenario"
                    if key == "scenario_sha256"
                    else f"{stored.get(key)!r} there, {manifest.get(key)!r} now"
                )
                if key == "spread":
                    shown = "a different spread"
                raise StoreError(
                    f"--resume: {option} differs from the stored campaign's ({shown}); "
                    "resume with the same arguments or choose another --out"
                )

    def _part_files(self) -> list[Path]:
        if not self.parts_dir.is_dir():
            return []
        return sorted(self.parts_dir.glob("part_*.json"))

    def _part_numbers(self) -> list[int]:
        numbers = []
        for path in self._part_files():
            try:
                numbers.append(int(path.stem.split("_", 1)[1]))
            except ValueError:
                continue
        return numbers

    def _count_parts(self) -> int:
        indices = set()
        for path in self._part_files():
            try:
                indices.update(int(item["sample"]) for item in json.loads(path.read_text()))
            except (OSError, ValueError, KeyError, TypeError):
                continue
        return len(indices)

    def _read_parts(self) -> None:
        for path in self._part_files():
            try:
                items = json.loads(path.read_text())
            except (OSError, ValueError) as error:
                raise StoreError(f"--resume: {path} is unreadable ({error})") from None
            for item in items:
                index = int(item["sample"])
                self.done[index] = item["records"]
                self._seeds[index] = int(item["seed"])

    def _clear_parts(self) -> None:
        for path in self._part_files():
            path.unlink()

    def check_samples(self, samples) -> None:
        """Refuses stored samples that were drawn differently from ``samples``.

        A stored sample whose seed differs from the one drawn now means the
        drawing changed (another version of the code): its records would not
        belong to this campaign.
        """
        for sample in samples:
            stored = self._seeds.get(sample.index)
            if stored is not None and stored != sample.seed:
                raise StoreError(
                    f"--resume: stored sample {sample.index} has seed {stored}, drawn now "
                    f"{sample.seed} (another version of msea_drake?): choose another --out"
                )

    def add(self, sample, records: list) -> None:
        """Keeps a finished sample; writes a batch when one is due."""
        self.done[sample.index] = records
        self._buffer.append({"sample": sample.index, "seed": sample.seed, "records": records})
        due = time.monotonic() - self._last_flush >= self.flush_s
        if due or len(self._buffer) >= self.flush_samples:
            self.flush()

    def flush(self) -> None:
        """Writes the waiting samples as one part file (atomically)."""
        if not self._buffer:
            return
        batch, self._buffer = self._buffer, []
        path = self.parts_dir / f"part_{self._next_part:06d}.json"
        write_text_atomically(path, json.dumps(batch, separators=(",", ":")))
        self._next_part += 1
        self._last_flush = time.monotonic()

"""Progress of long work: a tqdm bar on stderr."""

from __future__ import annotations


class Progress:
    """A tqdm bar on stderr, or nothing when not ``enabled`` (``--quiet``, library use)."""

    def __init__(self, total: int, enabled: bool, desc: str, unit: str = "run", initial: int = 0):
        self.bar = None
        if enabled:
            from tqdm import tqdm
            self.bar = tqdm(total=total, initial=initial, desc=desc, unit=unit, leave=False)

    def update(self, n=1):
        if self.bar is not None:
            self.bar.update(n)

    def close(self):
        if self.bar is not None:
            self.bar.close()

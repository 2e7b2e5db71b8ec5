"""Steer the machine's other work away from one core for the length of a timed run, and put it back.

What `isolcpus=N irqaffinity=...` does at boot, done at run time as far as a running kernel allows
(docs/generated-c.md "Worst-case step time"): every device interrupt's affinity, every other
thread's CPU mask and the unbound workqueues' mask are set to the remaining cores; what was there
before is saved and written back on exit. The kernel refuses some of it (per-CPU interrupts and
kernel threads bound to the core, or everything without root): those refusals are counted and
reported, never hidden. The timer tick and RCU callbacks on the core cannot be moved this way
(that needs `nohz_full` and `rcu_nocbs` at boot), nor can a hypervisor's preemption of the
virtual CPU.

Used as a context manager by bench_worst_case.py (`--steer`):

    with Steer(core=1) as s:
        ...            # the timed run
    print(s.summary)
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from types import TracebackType

PROC = Path("/proc")
WORKQUEUE = Path("/sys/devices/virtual/workqueue/cpumask")


def _cpulist(cores: set[int]) -> str:
    return ",".join(str(c) for c in sorted(cores))


def _threads() -> list[int]:
    """Every thread id the kernel lists (kernel threads included), but this process's own."""
    mine = {int(t.name) for t in (PROC / "self" / "task").iterdir()}
    out: list[int] = []
    for pid in PROC.iterdir():
        if pid.name.isdigit():
            try:
                out.extend(int(t.name) for t in (pid / "task").iterdir() if int(t.name) not in mine)
            except OSError:  # the process ended while being listed
                continue
    return out


@dataclass
class Steer:
    """Move interrupts, threads and unbound workqueues off `core` while the block runs."""

    core: int
    others: set[int] = field(init=False)
    irqs: dict[Path, str] = field(default_factory=dict)
    threads: dict[int, set[int]] = field(default_factory=dict)
    workqueue: str | None = None
    refused: dict[str, int] = field(default_factory=lambda: {"irq": 0, "thread": 0, "workqueue": 0})
    restored_failed: int = 0

    def __post_init__(self) -> None:
        self.others = set(range(os.cpu_count() or 1)) - {self.core}
        if not self.others:
            raise ValueError("steering needs at least two cores")

    def __enter__(self) -> "Steer":
        for irq in sorted(PROC.glob("irq/*/smp_affinity_list")):
            try:
                before = irq.read_text().strip()
                irq.write_text(_cpulist(self.others))
                self.irqs[irq] = before
            except OSError:
                self.refused["irq"] += 1
        for tid in _threads():
            try:
                before_mask = os.sched_getaffinity(tid)
                if self.core not in before_mask or not before_mask & self.others:
                    continue  # already away, or bound to this core alone (a per-CPU kernel thread)
                os.sched_setaffinity(tid, before_mask & self.others)
                self.threads[tid] = before_mask
            except OSError:
                self.refused["thread"] += 1
        try:
            self.workqueue = WORKQUEUE.read_text().strip()
            WORKQUEUE.write_text(format(sum(1 << c for c in self.others), "x"))
        except OSError:
            self.workqueue = None
            self.refused["workqueue"] += 1
        return self

    def __exit__(self, kind: type[BaseException] | None, value: BaseException | None,
                 tb: TracebackType | None) -> None:
        for irq, before in self.irqs.items():
            try:
                irq.write_text(before)
            except OSError:
                self.restored_failed += 1
        for tid, mask in self.threads.items():
            try:
                os.sched_setaffinity(tid, mask)
            except OSError:  # ended meanwhile: nothing to put back
                pass
        if self.workqueue is not None:
            try:
                WORKQUEUE.write_text(self.workqueue)
            except OSError:
                self.restored_failed += 1

    @property
    def summary(self) -> str:
        """One line: what was moved off the core, what the kernel refused, what could not be put back."""
        r = self.refused
        return (f"steered off core {self.core}: {len(self.irqs)} interrupts ({r['irq']} refused), "
                f"{len(self.threads)} threads ({r['thread']} refused), unbound workqueues "
                f"{'moved' if self.workqueue is not None else 'refused'}; "
                f"{self.restored_failed} settings not restored")

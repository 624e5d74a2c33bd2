"""What the server's processes are doing, read from /proc: its process tree, CPU time, resident memory."""

from __future__ import annotations

import os


def descendants(pid: int) -> list[int]:
    """Every process below ``pid`` (the forkserver, the workers)."""
    parents: dict[int, list[int]] = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as f:
                    ppid = int(f.read().split(") ")[1].split()[1])
            except (FileNotFoundError, IndexError, ValueError):
                continue
            parents.setdefault(ppid, []).append(int(entry))
    out, todo = [], [pid]
    while todo:
        for child in parents.get(todo.pop(), []):
            out.append(child)
            todo.append(child)
    return out


def cpu_s(pids: list[int]) -> float:
    """User + system CPU [s] used so far by ``pids`` (the ones still there)."""
    ticks = os.sysconf("SC_CLK_TCK")
    total = 0
    for pid in pids:
        try:
            with open(f"/proc/{pid}/stat") as f:
                fields = f.read().split(") ")[1].split()
            total += int(fields[11]) + int(fields[12])
        except (FileNotFoundError, IndexError):
            continue
    return total / ticks


def tree_rss_bytes(pid: int) -> int:
    """Resident memory [bytes] of ``pid`` and every process below it (the server, its workers)."""
    page = os.sysconf("SC_PAGE_SIZE")
    total = 0
    for p in (pid, *descendants(pid)):
        try:
            with open(f"/proc/{p}/statm") as f:
                total += int(f.read().split()[1]) * page
        except (OSError, IndexError):
            continue
    return total

"""How much memory this process can still allocate, as the system says.

The smallest of the kernel's MemAvailable (or free pages where there is no
/proc/meminfo), a cgroup v2 limit less its usage, and an address-space
limit (`ulimit -v`) less what the process has mapped. Standard library
only, in the base layer: the render's memory budget (`rasterizer.memory`)
and the OBJ reader's check before parsing (`scene.obj_scene`) both ask.
"""

from __future__ import annotations

import os

#: Address space the render's runtime maps once loaded, against `ulimit -v`:
#: Numba and LLVM (about 330 MiB measured), and per thread a stack and a malloc arena.
RUNTIME_MAPPING = 384 << 20
THREAD_MAPPING = 72 << 20


def available_memory() -> tuple[int, str]:
    """(bytes this process can still allocate, where the figure comes from)."""
    candidates: list[tuple[int, str]] = []
    meminfo = _read_meminfo()
    if "MemAvailable" in meminfo:
        candidates.append((meminfo["MemAvailable"], "available"))
    else:
        try:
            candidates.append((os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"), "free"))
        except (ValueError, OSError, AttributeError):
            pass
    cgroup = _cgroup_room()
    if cgroup is not None:
        candidates.append((cgroup, "left in this cgroup"))
    address_space = _address_space_room()
    if address_space is not None:
        candidates.append((address_space, "left under the address-space limit"))
    if not candidates:
        return 8 << 30, "assumed (the system does not say)"
    return min(candidates)


def _read_meminfo() -> dict[str, int]:
    """/proc/meminfo's figures in bytes, up to MemAvailable (its third line;
    every render asks, so the other fifty are not parsed)."""
    out: dict[str, int] = {}
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                name, _, rest = line.partition(":")
                parts = rest.split()
                if parts and parts[0].isdigit():
                    out[name] = int(parts[0]) * (1024 if len(parts) > 1 and parts[1] == "kB" else 1)
                if name == "MemAvailable":
                    break
    except OSError:
        pass
    return out


def _cgroup_room() -> int | None:
    """cgroup v2: memory.max less memory.current of this process's group."""
    try:
        with open("/proc/self/cgroup") as f:
            rel = next((line.strip().split("::", 1)[1] for line in f if line.startswith("0::")), None)
        if rel is None:
            return None
        base = os.path.join("/sys/fs/cgroup", rel.lstrip("/"))
        with open(os.path.join(base, "memory.max")) as f:
            limit = f.read().strip()
        if limit == "max":
            return None
        with open(os.path.join(base, "memory.current")) as f:
            current = int(f.read().strip())
        return max(int(limit) - current, 0)
    except (OSError, ValueError, IndexError):
        return None


def _address_space_room() -> int | None:
    try:
        import resource

        soft, _ = resource.getrlimit(resource.RLIMIT_AS)
    except (ImportError, OSError, ValueError):
        return None
    if soft == resource.RLIM_INFINITY:
        return None
    mapped = 0
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmSize:"):
                    mapped = int(line.split()[1]) * 1024
    except (OSError, ValueError):
        pass
    import sys

    if "numba" not in sys.modules:
        # Not yet mapped, counted against the same limit: Numba and LLVM
        # (about 330 MiB measured), a stack and a malloc arena per thread.
        mapped += RUNTIME_MAPPING + THREAD_MAPPING * (os.cpu_count() or 1)
    return max(int(soft) - mapped, 0)


__all__ = ["available_memory", "RUNTIME_MAPPING", "THREAD_MAPPING"]

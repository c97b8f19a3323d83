"""``python orphan_guard.py SUPERVISOR_PID PROGRAM [ARG…]``: run PROGRAM, killed with its supervisor.

The supervisor starts every service through this shim. It asks the kernel to SIGKILL the
process when its parent dies (``PR_SET_PDEATHSIG``, kept across ``exec``), checks that the
parent is still the supervisor (it may have died before the request took effect), then
replaces itself with PROGRAM, same PID. So a service dies with a SIGKILLed supervisor even
if it ignores SIGTERM, and a wrapper such as ``sh -c`` works as a service command.

The kernel sends the signal when the parent *thread* that forked ends: the supervisor
starts services from its main thread, which lives as long as the supervisor does.
Imports only the standard library, so the extra start costs a few tens of milliseconds.
"""

from __future__ import annotations

import ctypes
import os
import signal
import sys

_PR_SET_PDEATHSIG = 1
NO_SUPERVISOR_EXIT = 4
BAD_USAGE_EXIT = 2


def die_with_parent(parent: int) -> bool:
    """Arrange SIGKILL on the parent's death; False if ``parent`` is no longer the parent."""
    libc = ctypes.CDLL(None, use_errno=True)
    if libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0) != 0:
        error = ctypes.get_errno()
        raise OSError(error, f"prctl(PR_SET_PDEATHSIG): {os.strerror(error)}")
    return os.getppid() == parent


def main(argv: list[str]) -> int:
    if len(argv) < 2 or not argv[0].isdigit():
        print("usage: orphan_guard.py SUPERVISOR_PID PROGRAM [ARG...]", file=sys.stderr)
        return BAD_USAGE_EXIT
    if sys.platform.startswith("linux") and not die_with_parent(int(argv[0])):
        print(f"orphan_guard: supervisor {argv[0]} is gone; not starting", file=sys.stderr)
        return NO_SUPERVISOR_EXIT
    try:
        os.execvp(argv[1], argv[1:])
    except OSError as error:
        print(f"orphan_guard: cannot start {argv[1]!r}: {error}", file=sys.stderr)
        return 127
    return 0  # not reached: exec replaced this process


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

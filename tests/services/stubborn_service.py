"""A service that ignores SIGTERM and leaves a child behind: what the supervisor must stop.

Declares its liveliness token like a real service, starts ``sleep`` (in its process group)
and writes that PID to ``$STUBBORN_CHILD_FILE``, then waits forever.
"""

from __future__ import annotations

import os
import signal
import subprocess
import time

from toolcog.messages import Keys
from toolcog_services.runtime import (
    ENV_INSTANCE,
    ENV_NAMESPACE,
    credentials,
    endpoints,
    service_arguments,
)
from toolcog_services.zenoh_bus import ZenohBus

signal.signal(signal.SIGTERM, signal.SIG_IGN)
args = service_arguments("stubborn").parse_args([])
child = subprocess.Popen(["sleep", "300"])
with open(os.environ["STUBBORN_CHILD_FILE"], "w") as out:
    out.write(f"{child.pid}\n")
bus = ZenohBus.connect(endpoints(args), credentials(args))
bus.declare_alive(Keys(os.environ[ENV_NAMESPACE]).alive("stubborn", os.environ[ENV_INSTANCE]))
while True:
    time.sleep(1)

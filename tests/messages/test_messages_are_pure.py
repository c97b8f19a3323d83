"""toolcog's message modules and the stack commands load without Zenoh (DESIGN.md)."""

from __future__ import annotations

import subprocess
import sys


def test_messages_and_stack_commands_do_not_import_zenoh() -> None:
    code = (
        "import sys\n"
        "import toolcog.messages, toolcog.messages.augmentation, toolcog.messages.common\n"
        "import toolcog.messages.sensors, toolcog.commands.stack, toolcog.cli\n"
        "toolcog.cli.build_parser()\n"
        "print(sorted(m for m in sys.modules if m.split('.')[0] in ('zenoh', 'services')))\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "[]"

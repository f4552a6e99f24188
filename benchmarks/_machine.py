"""The machine line every benchmark prints (CPU model and core count)."""

from __future__ import annotations

import os
import platform
import re
import subprocess


def machine() -> str:
    """'<CPU model>, <n> cores' (lscpu's model name; the platform's processor string without it)."""
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True).stdout
        name = re.search(r"Model name:\s*(.+)", out).group(1).strip()
    except (OSError, AttributeError):
        name = platform.processor() or platform.machine()
    return f"{name}, {os.cpu_count()} cores"

"""Sub-commands of ``toolcog``; each module exposes ``register(subparsers)``."""

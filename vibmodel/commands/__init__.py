"""Sub-commands of the ``vibmodel`` CLI; each module exposes ``register(subparsers)``."""

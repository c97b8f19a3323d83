"""Wire contracts between toolcog processes: key expressions, message types, array codec.

Pure Python + numpy + pydantic: no transport library is imported here, so the same
messages can travel over Zenoh, a test double, or a file.
"""

from toolcog.messages.codec import MessageError, decode, encode, peek_type
from toolcog.messages.keys import Keys

__all__ = ["Keys", "MessageError", "decode", "encode", "peek_type"]

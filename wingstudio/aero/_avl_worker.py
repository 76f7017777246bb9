"""The isolated AVL process (see :func:`wingstudio.aero.avl.run_avl`): a loop reading
length-prefixed pickled arguments from standard input, running AVL here, and writing the pickled
``(status, result)`` back. AVL's own printing goes to standard error so it cannot corrupt the
stream; a Fortran ``STOP`` ends this process, not the caller's."""

import pickle
import struct
import sys

from wingstudio.aero.avl import AvlError, _run_here


def main() -> None:
    inp, out = sys.stdin.buffer, sys.stdout.buffer
    sys.stdout = sys.stderr
    while header := inp.read(8):
        args = pickle.loads(inp.read(struct.unpack("<Q", header)[0]))
        try:
            reply = ("ok", _run_here(*args))
        except AvlError as exc:
            reply = ("error", str(exc))
        data = pickle.dumps(reply)
        out.write(struct.pack("<Q", len(data)) + data)
        out.flush()


if __name__ == "__main__":
    main()

"""What a browser tab received from the viser server, decoded from its websocket frames.

viser 1.1 sends one binary frame per window of messages: two little-endian uint64 sizes, the
zstd-compressed msgpack ``{"messages", "timestampSec", "binaryBufferLengths"}``, then the numpy
buffers (8-byte aligned) that the messages reference as ``{"__binary_index": i, "dtype": ...}``.

Example::

    wire = WireLog.listen(context)       # before context.new_page()
    ...
    wire.updates("/live/arrows", "points")   # [(t_wall_s, array), ...]
"""

from __future__ import annotations

import re
import threading
import time
from dataclasses import dataclass, field
from typing import Any

import msgspec
import numpy as np
import zstandard


def decode_frame(payload: bytes) -> tuple[float, list[dict[str, Any]]]:
    """The server's send time (its ``perf_counter``, s) and the messages of one frame, binary
    placeholders replaced by flat numpy arrays."""
    inner_size = int.from_bytes(payload[:8], "little")
    compressed_size = int.from_bytes(payload[8:16], "little")
    inner = zstandard.ZstdDecompressor().decompress(payload[16:16 + compressed_size],
                                                    max_output_size=inner_size)
    body = msgspec.msgpack.decode(inner)
    buffers = []
    offset = 16 + compressed_size
    for length in body["binaryBufferLengths"]:
        offset += (8 - offset % 8) % 8
        buffers.append(payload[offset:offset + length])
        offset += length

    def resolve(value: Any) -> Any:
        if isinstance(value, dict):
            if "__binary_index" in value:
                return np.frombuffer(buffers[value["__binary_index"]], dtype=value["dtype"])
            return {k: resolve(v) for k, v in value.items()}
        if isinstance(value, list):
            return [resolve(v) for v in value]
        return value

    return float(body["timestampSec"]), [resolve(m) for m in body["messages"]]


@dataclass
class WireLog:
    """Every frame a page received: ``frames`` as (time handed to Python s, server send time
    s, messages). Playwright's sync API hands events over only inside its own calls, so the
    first time is late by up to the caller's polling interval; the second is exact."""

    frames: list[tuple[float, float, list[dict[str, Any]]]] = field(default_factory=list)
    _lock: threading.Lock = field(default_factory=threading.Lock)

    @staticmethod
    def listen(context) -> WireLog:
        """Log the frames of the next page opened in the Playwright ``context``."""
        log = WireLog()
        context.once("page", lambda page: page.on(
            "websocket", lambda ws: ws.on("framereceived", log.received)))
        return log

    def received(self, payload: bytes | str) -> None:
        if isinstance(payload, bytes):
            sent_s, messages = decode_frame(payload)
            with self._lock:
                self.frames.append((time.monotonic(), sent_s, messages))

    def messages(self, since_s: float = 0.0) -> list[tuple[float, dict[str, Any]]]:
        with self._lock:
            return [(t, m) for t, _, ms in self.frames if t >= since_s for m in ms]

    def updates(self, name: str, prop: str, since_s: float = 0.0) -> list[tuple[float, Any]]:
        """Values a scene node's ``prop`` was created with or updated to, in order."""
        out = []
        for t, m in self.messages(since_s):
            if m.get("name") != name:
                continue
            if m["type"] == "SceneNodeUpdateMessage" and prop in m.get("updates", {}):
                out.append((t, m["updates"][prop]))
            elif "props" in m and prop in m["props"]:
                out.append((t, m["props"][prop]))
        return out

    def frames_moving(self, name: str, since_s: float = 0.0) -> list[float]:
        """Server send times of the frames that moved node ``name`` (a position message)."""
        with self._lock:
            return [sent for t, sent, ms in self.frames if t >= since_s
                    and any(m["type"] == "SetPositionMessage" and m.get("name") == name
                            for m in ms)]

    def texts(self, pattern: re.Pattern[str], since_s: float = 0.0) -> list[tuple[float, str]]:
        """(server send time, text) of every GUI update whose text matches ``pattern``."""
        out = []
        with self._lock:
            for t, sent, ms in self.frames:
                if t < since_s:
                    continue
                for m in ms:
                    if m["type"] != "GuiUpdateMessage":
                        continue
                    out += [(sent, v) for v in m.get("updates", {}).values()
                            if isinstance(v, str) and pattern.search(v)]
        return out

"""The records of an MCAP file, read so that damage costs only the damaged part.

A record is an opcode byte, a little-endian uint64 length and that many bytes. Chunks (opcode
0x06) carry the CRC32 of their uncompressed records, so a damaged chunk is recognised (it does not
decompress, its CRC does not match, or its framing does not add up). Reading a file that may be
damaged (strict=False), a record that cannot be read is skipped: the scan resynchronises on the
next chunk whose opcode, length, framing and CRC are all valid and goes on from there, noting what
it skipped (`skipped`, with the number of messages the bad chunk's message index lists when that
index is intact). When no valid chunk follows, the rest is an incomplete tail (`truncated`), as a
writer killed mid-chunk leaves it. strict=True (a file with its footer: it should have no damage)
raises BagError at the first record that cannot be read.

Schemas and channels are written inside chunks (the mcap writer's way): when a skipped chunk held
a channel's definition, the messages of that channel in later chunks cannot be decoded; the reader
counts them in `BagReader.lost_messages` rather than guessing.
"""
from __future__ import annotations

import mmap
import os
import struct
from dataclasses import dataclass
from io import BytesIO
from typing import Iterator

from .types import _MCAP_MAGIC, BagError

_PREFIX = struct.Struct('<BQ')               # opcode, record length
_CHUNK_HEAD = struct.Struct('<QQQI')        # message start, message end, uncompressed size, uncompressed CRC
_U32 = struct.Struct('<I')
_U64 = struct.Struct('<Q')
_CHUNK, _MESSAGE_INDEX, _FOOTER = 0x06, 0x07, 0x02
_LAST_OPCODE = 0x0F                          # MCAP's opcodes are 0x01..0x0F; 0x00 is never written
_COMPRESSIONS = ('', 'zstd', 'lz4')
_MESSAGE_INDEX_ENTRY = 16                    # log time u64 + offset u64


@dataclass(frozen=True)
class Skipped:
    """A damaged stretch of the file that a scan skipped: bytes [start, end)."""

    start: int
    end: int
    reason: str
    messages: int | None = None              # messages listed by the bad chunk's index, if intact

    def describe(self) -> str:
        lost = f'{self.messages} messages' if self.messages is not None else 'an unknown number of messages'
        return f'skipped bytes {self.start}..{self.end} ({self.end - self.start} bytes, {lost}): {self.reason}'


def _record_readers() -> dict:
    from mcap.opcode import Opcode
    from mcap.records import (Attachment, AttachmentIndex, Channel, ChunkIndex, DataEnd, Footer, Header, Message,
                              MessageIndex, Metadata, MetadataIndex, Schema, Statistics, SummaryOffset)
    return {Opcode.ATTACHMENT: Attachment.read, Opcode.ATTACHMENT_INDEX: AttachmentIndex.read,
            Opcode.CHANNEL: Channel.read, Opcode.CHUNK_INDEX: ChunkIndex.read, Opcode.DATA_END: DataEnd.read,
            Opcode.FOOTER: Footer.read, Opcode.HEADER: Header.read,
            Opcode.MESSAGE: lambda stream, length: Message.read(stream, length),
            Opcode.MESSAGE_INDEX: MessageIndex.read, Opcode.METADATA: Metadata.read,
            Opcode.METADATA_INDEX: MetadataIndex.read, Opcode.SCHEMA: Schema.read, Opcode.STATISTICS: Statistics.read,
            Opcode.SUMMARY_OFFSET: SummaryOffset.read}


class _Bad(Exception):
    """A record that cannot be read (the reason is the message)."""


class RecordScan:
    """Iterate over the records of an MCAP file (chunks broken up into their records; message index
    records, which no reader here uses, left out)."""

    def __init__(self, path: str | os.PathLike, strict: bool):
        self.path, self.strict = path, strict
        self.skipped: list[Skipped] = []
        self.truncated = False
        self._readers = _record_readers()

    # -- one record
    def _chunk(self, buf, pos: int, length: int, exact: bool) -> list:
        """The records of the chunk at pos (whose body is `length` bytes), or _Bad."""
        from mcap.records import Chunk
        from mcap.stream_reader import breakup_chunk
        body = pos + _PREFIX.size
        if length < _CHUNK_HEAD.size + _U32.size + _U64.size:
            raise _Bad('chunk shorter than its header')
        start, end, size, crc = _CHUNK_HEAD.unpack_from(buf, body)
        (clen,) = _U32.unpack_from(buf, body + _CHUNK_HEAD.size)
        at = body + _CHUNK_HEAD.size + _U32.size
        if clen > max(map(len, _COMPRESSIONS)) or at + clen + _U64.size > body + length:
            raise _Bad('chunk compression field is garbled')
        compression = bytes(buf[at:at + clen]).decode('ascii', 'replace')
        if compression not in _COMPRESSIONS:
            raise _Bad(f'chunk compression {compression!r} is unknown')
        (rlen,) = _U64.unpack_from(buf, at + clen)
        data_at = at + clen + _U64.size
        used = data_at + rlen - body
        if used > length or (exact and used != length):
            raise _Bad('chunk framing does not add up (a length field is damaged)')
        if exact and crc == 0:
            raise _Bad('chunk without CRC')
        chunk = Chunk(compression=compression, data=bytes(buf[data_at:data_at + rlen]), message_start_time=start,
                      message_end_time=end, uncompressed_size=size, uncompressed_crc=crc)
        try:
            return breakup_chunk(chunk, validate_crc=True)
        except Exception as exc:   # zstd/lz4 errors, CRCValidationError, struct.error: no common base
            raise _Bad(f'chunk does not decode: {type(exc).__name__}: {exc}') from None

    def _read(self, buf, pos: int, size: int) -> tuple[list, int]:
        """(records, next position) of the record at pos, or _Bad."""
        from mcap.data_stream import ReadDataStream
        if pos + _PREFIX.size > size:
            raise _Bad('record header cut off')
        opcode, length = _PREFIX.unpack_from(buf, pos)
        if not 0 < opcode <= _LAST_OPCODE:
            raise _Bad(f'no MCAP record starts here (opcode 0x{opcode:02x})')
        nxt = pos + _PREFIX.size + length
        if nxt > size:
            raise _Bad(f'record (opcode 0x{opcode:02x}) of {length} bytes runs past the end of the file')
        if opcode == _CHUNK:
            return self._chunk(buf, pos, length, exact=False), nxt
        if opcode == _MESSAGE_INDEX:       # the readers use none: not parsed (the summary's indexes are rebuilt)
            return [], nxt
        body = bytes(buf[pos + _PREFIX.size:nxt])
        try:
            rec = self._readers[opcode](ReadDataStream(BytesIO(body)), length) if opcode == 0x05 else \
                self._readers[opcode](ReadDataStream(BytesIO(body)))
        except Exception as exc:   # struct.error, EndOfFile, UnicodeDecodeError: no common base
            raise _Bad(f'record (opcode 0x{opcode:02x}) does not parse: {type(exc).__name__}: {exc}') from None
        return [rec], nxt

    # -- after damage
    def _resync(self, buf, start: int, size: int) -> int | None:
        """The position of the next chunk at or after start whose length, framing and CRC are valid."""
        q = start
        while True:
            q = buf.find(bytes([_CHUNK]), q, size)
            if q < 0 or q + _PREFIX.size > size:
                return None
            (length,) = _U64.unpack_from(buf, q + 1)
            if q + _PREFIX.size + length <= size:
                try:
                    self._chunk(buf, q, length, exact=True)
                    return q
                except _Bad:
                    pass
            q += 1

    @staticmethod
    def _indexed_messages(buf, pos: int, size: int, resync: int) -> int | None:
        """Messages the message index records after the bad chunk at pos list, if they lead to resync."""
        if pos + _PREFIX.size > size:
            return None
        (length,) = _U64.unpack_from(buf, pos + 1)
        q, count = pos + _PREFIX.size + length, 0
        while q + _PREFIX.size <= resync and buf[q] == _MESSAGE_INDEX:
            (ilen,) = _U64.unpack_from(buf, q + 1)
            if q + _PREFIX.size + ilen > resync or ilen < 6:
                return None
            (entries,) = _U32.unpack_from(buf, q + _PREFIX.size + 2)
            count += entries // _MESSAGE_INDEX_ENTRY
            q += _PREFIX.size + ilen
        return count if q == resync else None

    def __iter__(self) -> Iterator:
        with open(self.path, 'rb') as f:
            size = os.fstat(f.fileno()).st_size
            if size < len(_MCAP_MAGIC):
                self.truncated = True
                return
            with mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ) as buf:
                pos = len(_MCAP_MAGIC)
                while pos < size:
                    try:
                        records, nxt = self._read(buf, pos, size)
                    except _Bad as bad:
                        if self.strict:
                            raise BagError(f'{self.path}: corrupt MCAP at byte {pos}: {bad}') from None
                        resync = self._resync(buf, pos + 1, size)
                        if resync is None:
                            self.truncated = True
                            return
                        self.skipped.append(Skipped(pos, resync, str(bad), self._indexed_messages(buf, pos, size, resync)))
                        pos = resync
                        continue
                    yield from records
                    if buf[pos] == _FOOTER:
                        return
                    pos = nxt
                if self.strict:
                    raise BagError(f'{self.path}: corrupt MCAP: it ends at byte {size} without its footer')
                self.truncated = True

"""recover_bag: a bag whose writer was killed made complete again."""
from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

from .qos import _parse_qos
from .reader import open_bag
from .types import METADATA_FILE, BagError
from .writer import BagWriter


@dataclass
class Recovery:
    """What recover_bag did: the bag folder, the messages kept, what it skipped."""

    folder: Path
    messages: int = 0
    skipped: list = field(default_factory=list)     # scan.Skipped: damaged stretches left out
    lost_messages: int = 0                          # messages whose channel was defined in a skipped chunk
    truncated: bool = False                         # the file ended in an incomplete record (a killed writer)
    already_complete: bool = False

    def report(self) -> list[str]:
        """One line per thing worth saying, the first one always."""
        if self.already_complete:
            return [f'{self.folder}: already complete, left as it is']
        lines = [f'recovered {self.messages} messages into {self.folder}'
                 + (' (the incomplete tail was dropped)' if self.truncated else '')]
        lines += [s.describe() for s in self.skipped]
        if self.lost_messages:
            lines.append(f'{self.lost_messages} messages left out: their channel was defined in a skipped chunk')
        return lines


def recover_bag(path: str | os.PathLike) -> Recovery:
    """Make a bag whose writer was killed complete again; returns what it did (Recovery).

    The readable part of the .mcap (every chunk that is intact: a damaged chunk in the middle is
    skipped and the reading goes on with the next valid chunk, see scan.RecordScan) is rewritten
    into a complete <name>.mcap (summary, statistics, metadata record) plus metadata.yaml; the
    original file is kept beside it as <name>.mcap.incomplete, so nothing is lost. A complete bag is
    left as it is. What was skipped is in the Recovery and in metadata.yaml's custom_data.
    """
    from mcap.records import Channel, Message, Metadata, Schema

    from ..run_metadata import RECORD_NAME
    reader = open_bag(path)
    if reader.complete and (reader.path.parent / METADATA_FILE).is_file():
        return Recovery(reader.path.parent, already_complete=True)
    src = reader.path.with_name(reader.path.name + '.incomplete')
    if src.exists():
        raise BagError(f'{src} already exists; fix: move it away before recovering {reader.path} again')
    reader.path.replace(src)
    reader.path, folder = src, src.parent
    types: dict[int, str] = {}
    channels: dict[int, tuple[str, str, list]] = {}
    with BagWriter(folder, src.name[:-len('.mcap.incomplete')], overwrite=True,
                   custom_data={'recovered_from': src.name}) as out:
        for rec in reader._records():
            if isinstance(rec, Message):
                if rec.channel_id not in channels and reader.skipped:
                    reader.lost_messages += 1
                    continue
                topic, type_name, qos = channels[rec.channel_id]
                out.write_serialized(topic, type_name, rec.data, rec.log_time, offered_qos=qos,
                                     publish_time_ns=rec.publish_time)
            elif isinstance(rec, Channel):
                channels[rec.id] = (rec.topic, types.get(rec.schema_id, ''),
                                    _parse_qos(rec.metadata.get('offered_qos_profiles', '')))
            elif isinstance(rec, Schema):
                types[rec.id] = rec.name
            elif isinstance(rec, Metadata) and rec.name == RECORD_NAME:   # what flew: kept as it was
                out.add_metadata(rec.name, dict(rec.metadata))
        out.custom_data['recovered_messages'] = str(out.message_count)
        out.custom_data['recovered_skipped'] = '; '.join(s.describe() for s in reader.skipped) or 'nothing'
        if reader.lost_messages:
            out.custom_data['recovered_lost_messages'] = str(reader.lost_messages)
        done = Recovery(folder, out.message_count, list(reader.skipped), reader.lost_messages, reader.truncated)
    return done

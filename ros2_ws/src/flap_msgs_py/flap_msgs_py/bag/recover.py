"""recover_bag: a bag whose writer was killed made complete again."""
from __future__ import annotations

import os
from pathlib import Path

from .qos import _parse_qos
from .reader import open_bag
from .types import METADATA_FILE, BagError
from .writer import BagWriter


def recover_bag(path: str | os.PathLike) -> Path:
    """Make a bag whose writer was killed complete again; returns the bag folder.

    The readable part of the .mcap (every complete chunk) is rewritten into a complete <name>.mcap
    (summary, statistics, metadata record) plus metadata.yaml; the original file is kept beside it as
    <name>.mcap.incomplete, so nothing is lost. A complete bag is left as it is.
    """
    from mcap.records import Channel, Message, Schema
    reader = open_bag(path)
    if reader.complete and (reader.path.parent / METADATA_FILE).is_file():
        return reader.path.parent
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
                topic, type_name, qos = channels[rec.channel_id]
                out.write_serialized(topic, type_name, rec.data, rec.log_time, offered_qos=qos,
                                     publish_time_ns=rec.publish_time)
            elif isinstance(rec, Channel):
                channels[rec.id] = (rec.topic, types.get(rec.schema_id, ''),
                                    _parse_qos(rec.metadata.get('offered_qos_profiles', '')))
            elif isinstance(rec, Schema):
                types[rec.id] = rec.name
        out.custom_data['recovered_messages'] = str(out.message_count)
    return folder

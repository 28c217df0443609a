"""Complete an MCAP file that a crash cut short, so strict readers open it too.

softbo's reader (and mcap's streaming reader) read a file without summary or footer, but some
tools insist on both (the `rosbags` library, readers that seek to the footer first). Before a
campaign is resumed, each cut-short file of its bag is rewritten with every whole record it
holds (the same schemas, channels, metadata records and messages, in the same order, with the
same times and sequence numbers; one chunk per trial as before) plus a summary and footer.

Nothing is lost and nothing is risked: the new file is written beside the old one, read back
and compared message by message, and only then renamed over it (atomically, fsynced). If the
comparison fails the old file stays as it was. Only the bytes of a record that was still
being written when the process died are dropped; they were never readable.
"""

import os
from itertools import zip_longest

from mcap.writer import CompressionType, IndexType, Writer

from softbo_common.interfaces import TRIALS_TOPIC

from .metadata import fsync_dir
from .reader import FileContent, read_mcap_file
from .writer import CHUNK_SIZE_BYTES

TRIALS_SUFFIX = TRIALS_TOPIC


class RepairError(RuntimeError):
    """The completed copy did not read back identical; the original was kept."""


def _layout(content: FileContent):
    schemas = [(s.id, s.name, s.encoding, bytes(s.data)) for s in content.schemas.values()]
    channels = [
        (c.id, c.schema_id, c.topic, c.message_encoding, dict(c.metadata))
        for c in content.channels.values()
    ]
    return sorted(schemas), sorted(channels), content.message_counts


def _same(a: FileContent, b: FileContent) -> bool:
    """Same schemas, channels and messages (compared one at a time, streaming)."""
    if _layout(a) != _layout(b):
        return False
    for m, n in zip_longest(a.messages(), b.messages()):
        if m is None or n is None:
            return False
        if (m.channel_id, m.log_time_ns, m.publish_time_ns, m.sequence, bytes(m.data)) != (
            n.channel_id,
            n.log_time_ns,
            n.publish_time_ns,
            n.sequence,
            bytes(n.data),
        ):
            return False
    return True


def complete_file(path: str) -> int:
    """Complete `path` if it was cut short; returns how many messages it holds (0: no change
    was needed: the file was complete, or empty)."""
    content = read_mcap_file(path)
    if content.complete or content.empty:
        return 0
    tmp = path + '.completing'
    if os.path.exists(tmp):
        os.unlink(tmp)  # left by an earlier attempt that died before the rename
    with open(tmp, 'xb') as f:
        w = Writer(
            f,
            chunk_size=CHUNK_SIZE_BYTES,
            compression=CompressionType.NONE,
            index_types=IndexType.ALL,
        )
        w.start(profile=content.profile, library=content.library)
        schema_ids, channel_ids = {}, {}
        for sid in sorted(content.schemas):
            s = content.schemas[sid]
            schema_ids[sid] = w.register_schema(name=s.name, encoding=s.encoding, data=s.data)
        for cid in sorted(content.channels):
            c = content.channels[cid]
            channel_ids[cid] = w.register_channel(
                topic=c.topic,
                message_encoding=c.message_encoding,
                schema_id=schema_ids.get(c.schema_id, 0),
                metadata=dict(c.metadata),
            )
        for record in content.metadata:
            w.add_metadata(record.name, dict(record.metadata))
        for m in content.messages():
            w.add_message(
                channel_id=channel_ids[m.channel_id],
                log_time=m.log_time_ns,
                data=m.data,
                publish_time=m.publish_time_ns,
                sequence=m.sequence,
            )
            if m.topic.endswith(TRIALS_SUFFIX):
                w.flush()  # one chunk per trial, as the campaign wrote them
        w.finish()
        f.flush()
        os.fsync(f.fileno())
    copy = read_mcap_file(tmp)
    ids_kept = all(schema_ids[k] == k for k in schema_ids) and all(
        channel_ids[k] == k for k in channel_ids
    )
    if not (copy.complete and ids_kept and _same(copy, content)):
        os.unlink(tmp)
        raise RepairError(
            f'the completed copy of {path} did not read back identical; the file was left as it was'
        )
    os.replace(tmp, path)
    fsync_dir(os.path.dirname(os.path.abspath(path)))
    return content.message_count

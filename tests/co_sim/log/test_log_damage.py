"""Damaged and cut-off logs: every reader reports the damage, recover keeps what holds.

The faults are injected here: one flipped bit at many positions of a short
log (every chunk's header and frame, its message index, the metadata records'
framing, the data end, the summary, the footer and the magics), and the same log
cut at every byte of its first and last chunk and at a sample elsewhere. The
original is read with ``mcap``'s own reader, so what the damaged copies are held
against does not come from the code under test.
"""

from __future__ import annotations

import struct

import numpy as np
import pytest
from mcap.reader import make_reader

from co_sim.cli import main
from co_sim.errors import LogError
from co_sim.log import read_run_log
from co_sim.log.scan import scan_log
from co_sim.log.tools import export_csv, recover_log
from co_sim.run.master import simulate
from co_sim.scenario.spec import builtin_scenario

# A short run, one step a chunk: three chunks of 1 s, about 10 kB in all.
_SHORT = {"duration_s": 3.0, "control_period_s": 1.0, "plant": {"internal_step_s": 0.01}}
_FOOTER = struct.Struct("<BQQQI")  # opcode, length, summary start, offsets start, CRC
_REPORTED = ("is damaged:", "is cut off:", "is not an MCAP file")


def _message_key(channel, message) -> tuple:
    return (channel.topic, message.log_time, message.publish_time, message.sequence, message.data)


@pytest.fixture(scope="module")
def short_log(tmp_path_factory) -> dict:
    """The short log's bytes, its summary and messages (read by ``mcap``), its RunLog."""
    path = tmp_path_factory.mktemp("short") / "log.mcap"
    scenario = builtin_scenario("case2").with_overrides(**_SHORT)
    assert simulate(scenario, plant="python", log_path=path).completed
    data = path.read_bytes()
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        messages = [_message_key(c, m) for _, c, m in reader.iter_messages(log_time_order=False)]
    chunks = summary.chunk_indexes
    assert len(chunks) == 3
    return {
        "path": path,
        "data": data,
        "summary": summary,
        "messages": messages,
        "log": read_run_log(path),
        "summary_start": _FOOTER.unpack_from(data, len(data) - 8 - _FOOTER.size)[2],
    }


def _chunk_messages(short_log: dict, index) -> set:
    """The original messages of one chunk (chunks hold disjoint time ranges)."""
    lo, hi = index.message_start_time, index.message_end_time
    return {m for m in short_log["messages"] if lo <= m[1] <= hi}


def _same_log(a, b) -> bool:
    return (
        a.run == b.run
        and a.result == b.result
        and a.topics == b.topics
        and all(
            np.array_equal(a.steps[k].view(np.uint8), b.steps[k].view(np.uint8)) for k in a.steps
        )
    )


def _flip_positions(short_log: dict) -> dict[int, str]:
    """Positions to flip a bit at, each with the part of the file it is in."""
    data, summary = short_log["data"], short_log["summary"]
    size, summary_start = len(data), short_log["summary_start"]
    where: dict[int, str] = {}

    def mark(positions, part):
        for p in positions:
            where.setdefault(p, part)

    mark(range(8), "magic")
    # opcode, length, both strings' lengths: the profile ("ros2", a ROS 2 bag since
    # format 3) sits between them; its text, like the library's, no check covers
    mark(range(8, 8 + 9 + 4), "header")
    library = 8 + 9 + 4 + len("ros2")
    mark(range(library, library + 4), "header")
    for record in summary.metadata_indexes:
        o = record.offset
        mark(range(o, o + 9 + 4 + len(record.name) + 8), f"metadata {record.name}")  # framing
    for k, index in enumerate(summary.chunk_indexes, start=1):
        o, n = index.chunk_start_offset, index.chunk_length
        fields = 9 + 8 + 8 + 8 + 4 + 4 + len(index.compression) + 8
        mark(range(o, o + fields + 24), f"chunk {k}")  # its header, the LZ4 frame's header
        mark(range(o + fields, o + n, 29), f"chunk {k}")  # through its data
        mark(range(o + n - 8, o + n), f"chunk {k}")  # the frame's end
        mark(range(o + n, o + n + index.message_index_length), f"index {k}")  # every byte
    mark(range(summary_start - 13, summary_start), "data end")
    mark(range(summary_start, size - 8 - _FOOTER.size, 11), "summary")  # under one CRC
    mark(range(size - 8 - _FOOTER.size, size - 8), "footer")
    mark(range(size - 8, size), "magic")
    return where


def test_every_flipped_bit_is_reported_or_harmless(short_log, tmp_path, capsys):
    data, original = short_log["data"], short_log["log"]
    chunks = short_log["summary"].chunk_indexes
    path, out, csv_dir = tmp_path / "flipped.mcap", tmp_path / "recovered.mcap", tmp_path / "csv"
    export_csv(short_log["path"], tmp_path / "original_csv")
    original_csv = {p.name: p.read_bytes() for p in (tmp_path / "original_csv").iterdir()}
    positions = _flip_positions(short_log)
    assert len(positions) > 500
    harmless = []
    for n, (pos, part) in enumerate(sorted(positions.items())):
        flipped = bytearray(data)
        flipped[pos] ^= 1 << (pos % 8)
        path.write_bytes(flipped)
        what = f"bit {pos % 8} of byte {pos} ({part})"
        # the readers: log info, replay, export all read through read_run_log's checks
        try:
            log = read_run_log(path)
        except LogError as exc:
            message = str(exc)
            assert any(s in message for s in _REPORTED), (what, message)
            if part.startswith("chunk"):  # which chunk, what time range
                index = chunks[int(part.split()[1]) - 1]
                t0, t1 = index.message_start_time / 1e9, index.message_end_time / 1e9
                assert f"t = {t0:.3f}-{t1:.3f} s" in message, (what, message)
            log = None
        else:
            assert _same_log(log, original), f"{what}: read silently altered values"
            harmless.append((pos, part))
        if n % 37 == 0:  # the commands themselves, on a sample: exit 2, one message
            capsys.readouterr()
            for argv in (
                ["log", "info", str(path)],
                ["replay", str(path), "--verify"],
                ["log", "export", str(path), "--csv", str(csv_dir)],
            ):
                code = main(argv)
                err = capsys.readouterr().err
                assert "Traceback" not in err
                assert code == (0 if log is not None else 2), (what, argv, err)
                if code == 2:
                    assert any(s in err for s in _REPORTED), (what, argv, err)
            if log is not None:
                assert {p.name: p.read_bytes() for p in csv_dir.iterdir()} == original_csv
                for p in csv_dir.iterdir():
                    p.unlink()
        # recover keeps every chunk the flip did not touch, and nothing that was not there
        out.unlink(missing_ok=True)
        try:
            recover_log(path, out)
        except LogError as exc:
            assert part in ("magic", "metadata run"), (what, str(exc))
            continue
        recovered = scan_log(out.read_bytes())
        assert recovered.problems == [], what
        kept = {_message_key(c, m) for c, m in recovered.messages()}
        assert kept <= set(short_log["messages"]), f"{what}: recover wrote a foreign message"
        for k, index in enumerate(chunks, start=1):
            if part != f"chunk {k}":
                assert _chunk_messages(short_log, index) <= kept, f"{what}: chunk {k} lost"
    # a flip no check sees changes nothing: it is inside a chunk's LZ4 data, where a
    # match may point at other bytes of equal value; everything else is reported
    fields = 9 + 8 + 8 + 8 + 4 + 4 + len("lz4") + 8
    for pos, part in harmless:
        assert part.startswith("chunk"), (pos, part)
        assert pos >= chunks[int(part.split()[1]) - 1].chunk_start_offset + fields + 24
    assert len(harmless) < len(positions) // 50


def _cut_offsets(short_log: dict) -> list[int]:
    """Every offset of the first and last chunk (and their indexes), and a sample elsewhere."""
    size = len(short_log["data"])
    offsets = set(range(0, 64)) | set(range(0, size + 1, 13)) | {size - 1, size}
    for index in (short_log["summary"].chunk_indexes[0], short_log["summary"].chunk_indexes[-1]):
        start = index.chunk_start_offset
        offsets |= set(range(start, start + index.chunk_length + index.message_index_length + 1))
    return sorted(offsets)


def test_a_log_cut_at_any_byte_is_recovered_up_to_its_last_complete_chunk(
    short_log, tmp_path, capsys
):
    data = short_log["data"]
    chunks = short_log["summary"].chunk_indexes
    originals = set(short_log["messages"])
    chunk_messages = [_chunk_messages(short_log, index) for index in chunks]
    path, out = tmp_path / "cut.mcap", tmp_path / "recovered.mcap"
    offsets = _cut_offsets(short_log)
    assert len(offsets) > 3000
    run_end = short_log["summary"].metadata_indexes[0]
    run_end = run_end.offset + run_end.length
    for n, cut in enumerate(offsets):
        path.write_bytes(data[:cut])
        out.unlink(missing_ok=True)
        if n % 50 == 0:  # the commands themselves, on a sample
            capsys.readouterr()
            code = main(["log", "recover", str(path), "-o", str(out)])
            err = capsys.readouterr().err
            assert code in (0, 2) and "Traceback" not in err, (cut, err)
            assert code == 0 or "error:" in err, (cut, err)
            info_code = main(["log", "info", str(path)])
            err = capsys.readouterr().err
            assert info_code == (0 if cut == len(data) else 2), (cut, err)
            assert "Traceback" not in err and (info_code == 0 or "error:" in err), (cut, err)
            continue
        try:
            recover_log(path, out)
        except LogError as exc:
            assert cut < run_end, (cut, str(exc))  # only without a complete run record
            continue
        assert cut >= run_end
        recovered = scan_log(out.read_bytes())
        assert recovered.problems == [], cut
        kept = {_message_key(c, m) for c, m in recovered.messages()}
        assert kept <= originals, f"cut at {cut}: recover wrote a foreign message"
        for index, messages in zip(chunks, chunk_messages, strict=True):
            if index.chunk_start_offset + index.chunk_length <= cut:
                assert messages <= kept, f"cut at {cut}: a complete chunk was dropped"


@pytest.mark.parametrize("size", [0, 5, 8, 9, 20, 38])
def test_a_stub_of_a_log_is_refused_with_a_message(short_log, tmp_path, capsys, size):
    path = tmp_path / "stub.mcap"
    path.write_bytes(short_log["data"][:size])
    recover = ["log", "recover", str(path), "-o", str(tmp_path / "r")]
    for argv in (["log", "info", str(path)], recover):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert "Traceback" not in err
        assert "not an MCAP file" in err if size < 8 else "'run' record" in err or "cut off" in err
    assert not (tmp_path / "r").exists()


def test_log_info_of_a_directory_says_it_is_a_directory(tmp_path, capsys):
    assert main(["log", "info", str(tmp_path)]) == 2
    assert "is a directory, not a log file" in capsys.readouterr().err


def test_recover_reports_the_chunk_it_drops(short_log, tmp_path, capsys):
    index = short_log["summary"].chunk_indexes[1]
    damaged = bytearray(short_log["data"])
    damaged[index.chunk_start_offset + index.chunk_length // 2] ^= 0x10
    path, out = tmp_path / "damaged.mcap", tmp_path / "recovered.mcap"
    path.write_bytes(damaged)
    assert main(["log", "recover", str(path), "-o", str(out)]) == 0
    err = capsys.readouterr().err
    t0, t1 = index.message_start_time / 1e9, index.message_end_time / 1e9
    assert f"dropped 1 damaged chunk(s): chunk 2 of 3 (bytes {index.chunk_start_offset}-" in err
    assert f"t = {t0:.3f}-{t1:.3f} s)" in err
    recovered = read_run_log(out)
    kept = set(recovered.steps["t"].tolist())
    assert kept == set(short_log["log"].steps["t"].tolist()) - {t0, t1}
    assert main(["log", "info", str(out)]) == 0
    assert "1 damaged chunk(s) dropped" in capsys.readouterr().out

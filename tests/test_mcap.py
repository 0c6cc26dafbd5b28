"""MCAP recordings (`tactic run --record run.mcap`): the file opens with the `mcap` reader, lists the expected
topics with their schemas, and the protobuf schemas it carries decode its vision and referee messages."""

from __future__ import annotations

import json
from pathlib import Path

from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from mcap.reader import make_reader  # the `record` extra, installed by .ci/run

from runtime.radio.mcaprec import TOPICS, McapSink
from runtime.radio.referee import encode_referee
from runtime.radio.ssllog import MESSAGE_SSL_REFBOX_2013, LogRecord
from tactic_dsl.cli import main

ATTACKER = str(Path(__file__).resolve().parent.parent / "examples" / "attacker.scene")


def _decoder(schema):
    fds = descriptor_pb2.FileDescriptorSet.FromString(schema.data)
    pool = descriptor_pool.DescriptorPool()
    for f in fds.file:
        pool.Add(f)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(schema.name))


def test_run_recording_opens_with_the_expected_topics_and_schemas(tmp_path, capsys):
    path = tmp_path / "run.mcap"
    code = main(["run", ATTACKER, "--lockstep", "--seconds", "2", "--iterations", "30", "--record", str(path)])
    assert code in (0, 1) and "Traceback" not in capsys.readouterr().err
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        channels = {c.topic: c for c in summary.channels.values()}
        assert set(channels) == set(TOPICS)
        schema = {t: summary.schemas[c.schema_id] for t, c in channels.items()}
        assert (schema["/vision"].name, schema["/vision"].encoding) == ("SSL_WrapperPacket", "protobuf")
        assert (schema["/referee"].name, schema["/referee"].encoding) == ("Referee", "protobuf")
        assert schema["/field"].name == "foxglove.SceneUpdate" and channels["/field"].message_encoding == "json"
        counts = {t: summary.statistics.channel_message_counts.get(c.id, 0) for t, c in channels.items()}
        for t in ("/vision", "/commands", "/world", "/tactic_states", "/plan", "/field"):
            assert counts[t] > 0, t
        assert counts["/world"] >= 100 and counts["/plan"] <= counts["/world"] / 10  # plans: at most 4 a second
        packet = _decoder(schema["/vision"])
        seen = {"robots": 0, "states": set(), "cylinders": 0}
        for _sch, ch, msg in reader.iter_messages():
            if ch.topic == "/vision":
                p = packet.FromString(msg.data)
                if p.HasField("detection"):
                    seen["robots"] = max(seen["robots"], len(p.detection.robots_blue) + len(p.detection.robots_yellow))
            elif ch.topic == "/tactic_states":
                seen["states"].update(json.loads(msg.data)["states"].values())
            elif ch.topic == "/field":
                ent = json.loads(msg.data)["entities"][0]
                seen["cylinders"] = len(ent["cylinders"])
                assert ent["frame_id"] == "field" and len(ent["spheres"]) == 1
            elif ch.topic == "/commands":
                assert {"team", "commands"} <= set(json.loads(msg.data))
        assert seen["robots"] == 4 and seen["cylinders"] == 4 and "get_ball" in seen["states"]
        assert reader.get_summary().statistics.message_count == sum(counts.values())
        meta = list(reader.iter_metadata())
        assert meta and meta[0].metadata["scene"] == "attacker_vs_keeper"


def test_referee_messages_are_recorded_with_their_schema(tmp_path):
    sink = McapSink(tmp_path / "r.mcap", {"scene": "x"})
    sink.write(LogRecord(5, MESSAGE_SSL_REFBOX_2013, encode_referee("HALT", command_counter=3)))
    assert not (tmp_path / "r.mcap").exists()  # appears when closed
    sink.close()
    with open(tmp_path / "r.mcap", "rb") as f:
        reader = make_reader(f)
        msgs = [(sch, ch, m) for sch, ch, m in reader.iter_messages(topics=["/referee"])]
        assert len(msgs) == 1 and msgs[0][2].log_time == 5
        ref = _decoder(msgs[0][0]).FromString(msgs[0][2].data)
        assert ref.command_counter == 3 and ref.Command.Name(ref.command) == "HALT"


def test_a_replayed_log_recorded_as_mcap_keeps_its_vision_and_times(tmp_path, capsys):
    """`--vision log://x.log.gz --record x.mcap`: the log's vision with the log's own timestamps, plus what the
    replay planned and sent (a match log turned into an MCAP file with our tactic's view of it)."""
    from runtime.radio.ssllog import MESSAGE_SSL_VISION_2014, read_log

    log = tmp_path / "run.log.gz"
    code = main(["run", ATTACKER, "--lockstep", "--seconds", "1.5", "--iterations", "30", "--record", str(log)])
    assert code in (0, 1)
    vision = [r for r in read_log(log) if r.type == MESSAGE_SSL_VISION_2014]
    path = tmp_path / "replay.mcap"
    assert main(["run", ATTACKER, "--vision", f"log://{log}", "--speed", "max", "--iterations", "30",
                 "--record", str(path)]) in (0, 1)
    assert "Traceback" not in capsys.readouterr().err
    with open(path, "rb") as f:
        got = [(m.log_time, m.data) for _s, _c, m in make_reader(f).iter_messages(topics=["/vision"])]
    assert got == [(r.timestamp_ns, r.data) for r in vision]
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
        counts = {c.topic: summary.statistics.channel_message_counts.get(c.id, 0) for c in summary.channels.values()}
    assert counts["/commands"] > 50 and counts["/tactic_states"] > 50

"""A ROS 2 bag written here with rosbags, read by `tr-prove monitor` through a
mapping file."""

from __future__ import annotations

import json

from conftest import REPO
from tr_proofs.cli import main
from tr_proofs.monitor.simulated import robot_run

# rosbags comes with the test extra: this file runs in CI, it is never skipped
BOTTLE = REPO / "theories" / "bottle_robot.tr"

MAPPING = """\
[percepts]
topic = "/percepts"
field = "data"
after = 0.06

[actions]
topic = "/actions"
field = "data"

[env.rot_spd]
topic = "/cmd_vel_measured"
field = "angular.z"

[env.fwd_spd]
topic = "/cmd_vel_measured"
field = "linear.x"

[env.bot_in_front]
topic = "/bottle_in_front"
field = "data"
"""


def write_bag(path, records, ros1=False):
    from rosbags.rosbag1 import Writer as Writer1
    from rosbags.rosbag2 import Writer as Writer2
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
    serialize = store.serialize_ros1 if ros1 else store.serialize_cdr
    String, Bool = store.types["std_msgs/msg/String"], store.types["std_msgs/msg/Bool"]
    Twist, Vector3 = store.types["geometry_msgs/msg/Twist"], store.types["geometry_msgs/msg/Vector3"]

    def twist(readings):
        return Twist(linear=Vector3(x=float(readings["fwd_spd"]), y=0.0, z=0.0),
                     angular=Vector3(x=0.0, y=0.0, z=float(readings["rot_spd"])))

    with (Writer1(path) if ros1 else Writer2(path, version=8)) as w:
        conns = {topic: w.add_connection(topic, msgtype, typestore=store) for topic, msgtype in (
            ("/percepts", String.__msgtype__), ("/actions", String.__msgtype__),
            ("/cmd_vel_measured", Twist.__msgtype__), ("/bottle_in_front", Bool.__msgtype__))}

        def put(topic, msg, ns):
            w.write(conns[topic], ns, serialize(msg, msg.__msgtype__))

        for r in records:
            ns = 1_000_000_000 + round(r["time"] * 1e9)
            # the readings just before the percepts are ε, those after the actions ε′
            put("/cmd_vel_measured", twist(r["env"]), ns - 2_000_000)
            put("/bottle_in_front", Bool(data=r["env"]["bot_in_front"]), ns - 1_000_000)
            put("/percepts", String(data="[" + ", ".join(r["percepts"]) + "]"), ns)
            put("/actions", String(data="[" + ", ".join(r["actions"]) + "]"), ns + 1_000_000)
            put("/cmd_vel_measured", twist(r["env_after"]), ns + 50_000_000)
            put("/bottle_in_front", Bool(data=r["env_after"]["bot_in_front"]), ns + 51_000_000)


def monitor(capsys, *args):
    code = main(["monitor", *map(str, args)])
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err
    return code, out, err


def test_a_ros2_bag_is_read_through_a_mapping_file(capsys, tmp_path):
    bag = tmp_path / "run"
    write_bag(bag, robot_run(70, slip_at=64))
    mapping = REPO / "docs" / "monitor" / "bottle_robot_bag.toml"  # the documented example
    code, out, err = monitor(capsys, BOTTLE, "--log", bag, "--mapping", mapping, "--json")
    assert err == ""
    doc = json.loads(out)
    table = {a["label"]: a for a in doc["assumptions"]}
    assert doc["steps"] == 70 and doc["conformance"]["steps_checked"] == 70 and doc["conformance"]["differences"] == 0
    assert [label for label, a in table.items() if a["violations"]] == ["(1)"]
    first = table["(1)"]["first_violation"]
    assert first["step"] == 64 and abs(first["time"] - 6.3) < 1e-9 and first["env_after"]["rot_spd"].startswith("0.4")


def test_a_mapping_that_names_a_missing_topic_is_located(capsys, tmp_path):
    bag = tmp_path / "run"
    write_bag(bag, robot_run(3))
    mapping = tmp_path / "map.toml"
    mapping.write_text(MAPPING.replace('"/bottle_in_front"', '"/bottle"'), encoding="utf-8")
    code, out, err = monitor(capsys, BOTTLE, "--log", bag, "--mapping", mapping)
    assert code == 2 and f"{mapping}:19:9: error: the bag has no topic /bottle (for env.bot_in_front)" in err


def test_a_bag_without_a_mapping_is_a_usage_error(capsys, tmp_path):
    bag = tmp_path / "run"
    write_bag(bag, robot_run(3))
    code, out, err = monitor(capsys, BOTTLE, "--log", bag)
    assert code == 2 and "needs a mapping file" in err


def test_a_ros1_bag_is_read_through_the_same_mapping(capsys, tmp_path):
    bag = tmp_path / "run.bag"
    write_bag(bag, robot_run(70, unseen_at=20), ros1=True)
    mapping = REPO / "docs" / "monitor" / "bottle_robot_bag.toml"
    code, out, err = monitor(capsys, BOTTLE, "--log", bag, "--mapping", mapping, "--json")
    doc = json.loads(out)
    table = {a["label"]: a for a in doc["assumptions"]}
    assert code == 1 and doc["steps"] == 70
    assert [label for label, a in table.items() if a["violations"]] == ["(5)"]
    assert table["(5)"]["first_violation"]["step"] == 20

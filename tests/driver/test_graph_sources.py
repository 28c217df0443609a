"""softbo_common.graph_sources: who publishes, from (namespace, node name) entries (no ROS)."""
from softbo_common.graph_sources import (FOREIGN, TRUSTED, UNKNOWN_NAME, UNKNOWN_NAMESPACE,
                                         UNKNOWN_YET, classify, classify_all, full_name)


def test_full_names_in_the_root_and_in_a_namespace():
    assert full_name("/", "camera") == "/camera"
    assert full_name("/lab1", "camera") == "/lab1/camera"
    assert full_name("/lab1/", "camera") == "/lab1/camera"


def test_an_unnamed_writer_is_unknown_yet_not_foreign():
    assert classify(("/", "camera"), "/camera") == TRUSTED
    assert classify(("/lab1", "camera"), "/camera") == FOREIGN      # another namespace
    assert classify(("/", "forger"), "/camera") == FOREIGN
    assert classify((UNKNOWN_NAMESPACE, UNKNOWN_NAME), "/camera") == UNKNOWN_YET
    assert classify(("/", UNKNOWN_NAME), "/camera") == UNKNOWN_YET


def test_classify_all_groups_the_full_names():
    got = classify_all([("/", "camera"), (UNKNOWN_NAMESPACE, UNKNOWN_NAME), ("/", "injector")],
                       "/camera")
    assert got == {TRUSTED: ["/camera"],
                   UNKNOWN_YET: [f"{UNKNOWN_NAMESPACE}/{UNKNOWN_NAME}"],
                   FOREIGN: ["/injector"]}

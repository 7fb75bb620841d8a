"""Task files: round trip and errors that name the file and line."""

import pytest

from mrta_env import TaskFileError, TaskSpec, read_task_file, write_task_file


def test_round_trip_with_optional_columns(tmp_path):
    tasks = [TaskSpec(1.5, -2.25, 3), TaskSpec(-4.0, 4.0, 5, arrival_time=12.5, deadline=90.0,
                                                   priority=2.0)]
    path = tmp_path / "w.csv"
    write_task_file(path, tasks)
    assert read_task_file(path) == tasks
    assert path.read_text().splitlines()[0] == "x,y,inspections,arrival_time,deadline,priority"


def test_plain_file(tmp_path):
    path = tmp_path / "w.csv"
    path.write_text("# a comment\nx,y,inspections\n1,2,3\n\n-1.5,0,4\n")
    assert read_task_file(path) == [TaskSpec(1.0, 2.0, 3), TaskSpec(-1.5, 0.0, 4)]


@pytest.mark.parametrize("body, where, fragment", [
    ("x,y,inspections\n1,2,three\n", ":2", "'inspections' must be an integer"),
    ("x,y,inspections\n1,2,3\n1,nan,3\n", ":3", "must be finite"),
    ("x,y\n1,2\n", ":1", "lacks column"),
    ("x,y,inspections,colour\n1,2,3,red\n", ":1", "unknown column"),
    ("x,y,inspections\n1,2\n", ":2", "expected 3 fields"),
    ("x,y,inspections\n1,2,0\n", ":2", "inspections must be an integer >= 1"),
    ("x,y,inspections,arrival_time\n1,2,3,-4\n", ":2", "arrival_time must be >= 0"),
    ("x,y,inspections\n", "", "no tasks"),
    ("", "", "empty task file"),
])
def test_errors_name_file_and_line(tmp_path, body, where, fragment):
    path = tmp_path / "bad.csv"
    path.write_text(body)
    with pytest.raises(TaskFileError) as err:
        read_task_file(path)
    assert f"bad.csv{where}" in str(err.value)
    assert fragment in str(err.value)


def test_missing_file(tmp_path):
    with pytest.raises(TaskFileError, match="cannot read"):
        read_task_file(tmp_path / "nope.csv")

"""Running ``gyro-sim`` in-process in tests."""
from gyro_sim_ros.cli import main


def run(argv, capsys):
    """(exit code, stdout, stderr) of ``gyro-sim argv``; any other exception fails the test."""
    try:
        code = main(argv)
    except SystemExit as exc:
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err

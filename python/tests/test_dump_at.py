"""`hqp run --dump-at T`: the problems of the tick at T, as files `hqp solve`
reads, one per problem that tick solved; a time outside the run is refused
before the first tick."""
import glob
import json
import os
import subprocess

from hqp_cli import HQP, ROOT, outputs, run

SWAP = os.path.join(ROOT, "scenarios", "swap.yaml")


def test_dump_at_writes_every_problem_of_the_tick(tmp_path):
    # 1.5 s: inside the first reorder (0-5 s), so the tick solves several problems.
    r = run(SWAP, tmp_path, "--duration", "2", "--dump-at", "1.5", "--dump-at", "0.2")
    assert r.returncode == 0, r.stderr
    _, rows = outputs(tmp_path)
    for at in ("1.5", "0.2"):
        files = sorted(glob.glob(os.path.join(tmp_path, "problems", "t=" + at, "*.json")))
        row = next(x for x in rows if abs(float(x["time"]) - float(at)) < 1e-9)
        assert len(files) == int(row["problems"]) and len(files) > 1, (files, row["problems"])
        names = [os.path.basename(f) for f in files]
        assert "main.json" in names
        for f in files:
            s = subprocess.run([HQP, "solve", f, "--json"], capture_output=True, text=True)
            assert s.returncode == 0, s.stderr
            assert json.loads(s.stdout)["status"] == "optimal"


def test_dump_at_outside_the_run_is_refused(tmp_path):
    r = run(SWAP, tmp_path, "--duration", "1", "--dump-at", "3")
    assert r.returncode == 2
    assert "--dump-at" in r.stderr and "outside the run" in r.stderr
    assert not os.path.exists(os.path.join(tmp_path, "problems"))


def test_run_scenario_dump_at_from_python(tmp_path):
    import hqp

    hqp.run_scenario(SWAP, out_dir=str(tmp_path), duration=1.0, dump_at=[0.5])
    main = os.path.join(tmp_path, "problems", "t=0.5", "main.json")
    h = hqp.readProblemFile(main)
    assert h.n == 7

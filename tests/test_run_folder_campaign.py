"""The run-folder contract's campaign side: CampaignFolder / CampaignIndex, the exit-log parser, the
atomic writer and JSON sanitiser, the shared flow rules (no LAMMPS)."""

import json
import math
import os

import numpy as np
import pytest

from silo_lmp.run_folder import ExitLogError, exit_log, flow_rules
from silo_lmp.run_folder.campaign import (CampaignFolder, CampaignIndex, Counts, PileEntry, RunEntry,
                                          RunResult)
from silo_lmp.run_folder.jsonfile import atomic_write_text, plain, tmp_name

#: an index as silo-lmp wrote it before the typed index (key order as the driver built it), with a key
#: this silo-lmp does not know in a run, in a result and at the top
OLD_INDEX = {
    "campaign": "tiny", "folder": "/x/tiny", "updated": 1700000000.25,
    "driver": {"pid": 12, "host": "h", "state": "finished"},
    "counts": {"pending": 0, "queued": 0, "running": 0, "done": 1, "failed": 1},
    "runs": [
        {"name": "D3.5", "values": {"container.hole": 3.5}, "hash": "ab", "status": "done", "folder": "/x/tiny/runs/D3.5",
         "pile": None, "wall_time_s": 1.5, "task_wall_s": 2.0, "attempt": "a1", "started": 1.0, "finished": 3.0,
         "host": "h", "worker_pid": 7, "dask_worker": "tcp://w", "reused": False,
         "result": {"settle_steps": 4000, "flow_steps": 5000, "final_step": 9000, "wall_per_step": 1.6e-4,
                    "flux": 12.5, "flux_sem": 0.25, "rel_error": 0.02, "n_blocks": 4, "future_key": [1, 2]},
         "note_from_the_future": True},
        {"name": "D4.5", "values": {"container.hole": 4.5}, "hash": "cd", "status": "failed", "folder": "/x/f",
         "pile": "p1", "wall_time_s": None, "error": "LAMMPS error: lost atoms"},
    ],
    "piles": [{"name": "p1", "hash": "ef", "status": "done", "folder": "/x/tiny/piles/p1", "runs": ["D4.5"],
               "reused": True, "wall_time_s": 0.5, "settle_steps": 3000}],
    "engine": {"kind": "local", "workers": 2, "start_s": 0.5, "stop_s": 0.25},
    "analysis": {"folder": "/x/tiny/analysis", "beverloo": {"all": {"params": {"C": 1.0, "k": 0.8}}}},
    "also_new": 1,
}


def test_an_old_index_loads_typed_and_is_rewritten_byte_identical(tmp_path):
    text = json.dumps(OLD_INDEX, indent=1) + "\n"
    (tmp_path / "index.json").write_text(text)
    cf = CampaignFolder(tmp_path)
    idx = cf.read_index()
    assert json.dumps(idx.to_dict(), indent=1) + "\n" == text
    r = idx.run("D3.5")
    assert isinstance(r, RunEntry) and isinstance(r.result, RunResult)
    assert (r.result.flux, r.result.flux_sem, r.result.n_blocks) == (12.5, 0.25, 4)
    assert r.result.extra == {"future_key": [1, 2]} and r.extra == {"note_from_the_future": True}
    assert idx.run("D4.5").result is None and idx.run("D4.5").error.startswith("LAMMPS")
    assert isinstance(idx.pile("p1"), PileEntry) and idx.pile("p1").settle_steps == 3000
    assert idx.driver.state == "finished" and idx.engine.workers == 2 and idx.extra == {"also_new": 1}
    assert [e.name for e in idx.done_runs()] == ["D3.5"]
    assert idx.count() == {"pending": 0, "queued": 0, "running": 0, "done": 1, "failed": 1}
    with pytest.raises(KeyError, match="no run 'D9'"):
        idx.run("D9")


def test_entries_record_new_keys_in_order_and_drop_them():
    e = RunEntry.new(name="a", status="pending")
    e.update(status="done", reused=False, note=3)
    e.error = "x"                  # an attribute set later is recorded too
    assert list(e.to_dict()) == ["name", "status", "reused", "note", "error"]
    e.drop("error")
    e.drop("never")               # absent: nothing happens (dict.pop(key, None))
    assert e.to_dict() == {"name": "a", "status": "done", "reused": False, "note": 3}
    assert e.get("note") == 3 and e.get("error", "-") == "-" and e.has("reused") and not e.has("error")
    # a dict given for a nested entry becomes the typed entry
    e.update(result={"flux": 2.0})
    assert isinstance(e.result, RunResult) and e.result.flux == 2.0
    assert Counts.new().to_dict() == {}


def test_write_index_refreshes_counts_and_comparable_leaves_timings_out(tmp_path):
    runs = [RunEntry.new(name="a", status="done", wall_time_s=1.0, folder="/f", result={"flux": 1.0,
                                                                                          "wall_per_step": 2.0}),
            RunEntry.new(name="b", status="failed", error="boom")]
    idx = CampaignIndex.start("c", tmp_path, runs, [PileEntry.new(name="p", status="done", wall_time_s=3.0)])
    cf = CampaignFolder(tmp_path)
    cf.write_index(idx)
    on_disk = json.loads(cf.index_file.read_text())
    assert on_disk["counts"] == {"pending": 0, "queued": 0, "running": 0, "done": 1, "failed": 1}
    assert list(on_disk) == ["campaign", "folder", "updated", "driver", "counts", "runs", "piles"]
    assert on_disk["driver"]["pid"] == os.getpid() and on_disk["driver"]["state"] == "running"
    assert idx.comparable() == {"campaign": "c", "runs": [{"name": "a", "status": "done", "result": {"flux": 1.0}},
                                                          {"name": "b", "status": "failed"}],
                                "piles": [{"name": "p", "status": "done"}]}
    assert not [p.name for p in tmp_path.iterdir() if p.name.startswith(".")]   # no temporary file left


def test_campaign_folder_names_its_parts(tmp_path):
    cf = CampaignFolder(tmp_path)
    assert not cf.is_campaign
    with pytest.raises(FileNotFoundError, match="no index.json: not a campaign folder"):
        cf.read_index()
    (tmp_path / "index.json").write_text("{not json")
    with pytest.raises(ValueError, match="index.json: not valid JSON"):
        cf.read_index()
    assert (cf.runs_dir, cf.piles_dir, cf.state_dir, cf.runs_table, cf.campaign_file) == (
        tmp_path / "runs", tmp_path / "piles", tmp_path / "state", tmp_path / "analysis" / "runs.csv",
        tmp_path / "campaign.yaml")
    assert cf.run_dir("D3") == tmp_path / "runs" / "D3" and cf.pile_dir("p") == tmp_path / "piles" / "p"


LOG = "# silo-lmp exit log v1\n# columns: step id x vx vy\n5400 3 0.5 0.25 -1.5\n\n6000 7 -0.125 0 -2\n"


def test_the_exit_log_parser_reads_rows_and_names_the_bad_line(tmp_path):
    assert exit_log.parse_exit_lines(LOG.splitlines()) == [(5400, 3, 0.5, 0.25, -1.5), (6000, 7, -0.125, 0.0, -2.0)]
    assert exit_log.last_exit_step(LOG) == 6000 and exit_log.last_exit_step("") is None
    assert exit_log.last_exit_step(LOG.split("5400")[0]) is None          # header only
    # the writer's lines read back to the same rows
    rows = exit_log.parse_exit_lines(LOG.splitlines())
    assert exit_log.parse_exit_lines(exit_log.exit_log_lines(rows)) == rows
    p = tmp_path / "exits.log"
    p.write_text(LOG)
    assert exit_log.read_exit_rows(p) == rows
    for bad, msg in (("# exit log\n", "line 1 is '# exit log'"),
                     (LOG + "6100 8 0.1\n", "line 6: 3 fields, expected 5"),
                     (LOG + "6100 8 x 0 0\n", "line 6: non-numeric field"),
                     (LOG + "6100 0 0 0 0\n", "a grain id >= 1"),
                     (LOG + "6100 8 nan 0 0\n", "finite x vx vy"),
                     (LOG.replace("step id x vx vy", "step id x vy vx"), "line 2: columns")):
        with pytest.raises(ExitLogError, match=msg):
            exit_log.parse_exit_lines(bad.splitlines(), "e.log")
    with pytest.raises(FileNotFoundError):
        exit_log.read_exit_rows(tmp_path / "none.log")


def test_the_analysis_reads_exit_logs_through_the_one_parser(tmp_path):
    from silo_lmp.analysis.exits import read_exit_log
    from silo_lmp.runner import detectors

    p = tmp_path / "exits.log"
    p.write_text(LOG)
    ev = read_exit_log(p, 1e-3)
    assert ev.step.tolist() == [5400, 6000] and ev.time == pytest.approx([5.4, 6.0]) and ev.id.tolist() == [3, 7]
    assert detectors.last_exit_step is exit_log.last_exit_step     # the runner's jam detector uses the same parser


def test_plain_and_the_atomic_writer(tmp_path):
    data = {1: np.float64(math.nan), "a": np.arange(3), "b": (np.int64(2), np.bool_(True)), "c": math.inf,
            "d": [np.float32(0.5)]}
    assert plain(data) == {"1": None, "a": [0, 1, 2], "b": [2, True], "c": None, "d": [0.5]}
    assert json.dumps(plain(data))                    # JSON-able
    p = atomic_write_text(tmp_path / "f.txt", "x\n")
    assert p.read_text() == "x\n" and tmp_name(p).name == f".f.txt.tmp{os.getpid()}"
    assert sorted(q.name for q in tmp_path.iterdir()) == ["f.txt"]


def test_the_fitted_blocks_leave_two_blocks_of_transient_and_twenty_samples():
    # 10 blocks + 2 of transient in 60000 flow steps: blocks of 5000; the cap wins for long runs
    assert flow_rules.fitted_block_steps(60000, 10, 10000) == 5000
    assert flow_rules.fitted_block_steps(10**7, 10, 10000) == 10000
    assert flow_rules.fitted_block_steps(5, 10, 10000) == 1
    assert flow_rules.fitted_sample_steps(5000, 1000) == 250       # 20 samples
    assert flow_rules.fitted_sample_steps(10**6, 1000) == 1000
    assert flow_rules.fitted_sample_steps(3, 1000) == 1
    assert [flow_rules.resolve_engine(e, n) for e, n in (("auto", 1), ("auto", 2), ("lmp", 1), ("python", 1))] == \
        ["python", "lmp", "lmp", "python"]
    assert set(flow_rules.STEADY_FLOW_MODES) < set(flow_rules.EXIT_LOGGED_MODES)

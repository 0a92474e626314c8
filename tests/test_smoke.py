"""Installation-level checks: the plugin is found and registered with no flags."""

import os
import subprocess
import sys

import silo_lmp
from silo_lmp.lmp import new_lammps


def test_plugin_dir_has_plugin():
    assert os.path.isfile(os.path.join(silo_lmp.plugin_dir(), "silolmpplugin.so"))


def test_lammps_module_registers_gran_wca_without_ld_library_path():
    code = (
        "import silo_lmp, lammps\n"
        "l = lammps.lammps(cmdargs=['-screen','none','-log','none'])\n"
        "print(l.has_style('pair','gran/wca'))\n"
    )
    env = {k: v for k, v in os.environ.items() if k not in ("LD_LIBRARY_PATH", "LAMMPS_PLUGIN_PATH")}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert out.stdout.strip().endswith("True")


def test_doctor_reports_ok():
    from silo_lmp.commands.doctor import diagnose

    lines, problems = diagnose()
    assert problems == [], problems
    assert any("gran/wca" in line and "registered" in line for line in lines)
    assert any("silo/wall/rough" in line and "registered" in line for line in lines)


def test_new_lammps_has_style():
    lmp = new_lammps()
    try:
        assert lmp.has_style("pair", "gran/wca")
    finally:
        lmp.close()


def _plugin_loads(text: str) -> int:
    return sum(1 for line in text.splitlines() if line.startswith("Loaded ") and "plugins from" in line)


def test_plugin_loads_once_in_process(tmp_path):
    # issue 12: `import lammps` (entry point) and new_lammps both put the folder on the path
    log = tmp_path / "log.lammps"
    lmp = new_lammps(["-log", str(log), "-screen", "none"])
    try:
        assert lmp.has_style("pair", "gran/wca")
    finally:
        lmp.close()
    assert _plugin_loads(log.read_text()) == 1


def test_plugin_loads_once_in_the_runner_subprocess(tmp_path, monkeypatch):
    from silo_lmp.lmp import lammps_env
    from silo_lmp.runner.run import _lmp_binary

    (tmp_path / "in.test").write_text("pair_style gran/wca\n")
    # a user who also put the folder on the path: still loaded once
    monkeypatch.setenv("LAMMPS_PLUGIN_PATH", f"{silo_lmp.plugin_dir()}:{silo_lmp.plugin_dir()}")
    out = subprocess.run([_lmp_binary(), "-in", "in.test", "-log", "none"], cwd=tmp_path, env=lammps_env(),
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stdout[-2000:]
    assert _plugin_loads(out.stdout) == 1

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


def test_new_lammps_has_style():
    lmp = new_lammps()
    try:
        assert lmp.has_style("pair", "gran/wca")
    finally:
        lmp.close()

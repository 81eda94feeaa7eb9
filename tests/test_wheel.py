"""What a user installs from the wheel works outside the checkout: the wheel is built, installed
into a fresh virtual environment, and its `walkopt codegen` generates a C MPC that builds and runs."""

import shutil
import subprocess
import sys
import sysconfig
import venv
import zipfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def test_wheel_carries_the_c_sources_and_generates_a_c_mpc(tmp_path):
    src = tmp_path / "src"  # built from a copy: the build leaves build/ and *.egg-info behind
    skip = shutil.ignore_patterns("__pycache__", "*.egg-info")
    for name in ("walkopt", "codegen"):
        shutil.copytree(REPO / name, src / name, symlinks=True, ignore=skip)
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(REPO / name, src / name)
    dist = tmp_path / "dist"
    r = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps",
                        "-q", "-w", str(dist), str(src)], capture_output=True, text=True, timeout=300)  # fmt: skip
    assert r.returncode == 0, r.stderr
    (wheel,) = dist.glob("walkopt-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    for f in (
        "templates/walkopt_lmpc.c",
        "templates/Makefile",
        "solver/wqp.c",
        "harness/bench_lmpc.c",
        "templates/walkopt_nmpc.c",
        "templates/Makefile.nmpc",
        "templates/CMakeLists.nmpc.txt",
        "harness/bench_nmpc.c",
    ):
        assert f"walkopt/codegen/sources/{f}" in names

    env_dir = tmp_path / "env"
    venv.create(env_dir, with_pip=True)
    py = env_dir / "bin" / "python"
    # The fresh environment sees this one's dependencies (casadi, numpy, ...) through a path line,
    # which does not run this environment's .pth files: its editable walkopt stays invisible.
    site = subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
                          capture_output=True, text=True, check=True).stdout.strip()  # fmt: skip
    (Path(site) / "deps.pth").write_text(sysconfig.get_path("purelib") + "\n")
    r = subprocess.run([str(py), "-m", "pip", "install", "-q", "--no-deps", str(wheel)],
                       capture_output=True, text=True, timeout=300)  # fmt: skip
    assert r.returncode == 0, r.stderr

    work = tmp_path / "elsewhere"
    work.mkdir()
    where = subprocess.run([str(py), "-c", "import walkopt; print(walkopt.__file__)"], cwd=work,
                           capture_output=True, text=True, check=True).stdout  # fmt: skip
    assert where.startswith(str(env_dir))
    r = subprocess.run([str(env_dir / "bin" / "walkopt"), "codegen", "--out", "gen"], cwd=work,
                       capture_output=True, text=True, timeout=600)  # fmt: skip
    assert r.returncode == 0, r.stderr
    r = subprocess.run(["make", "-C", "gen", "run"], cwd=work, capture_output=True, text=True,
                       timeout=300)  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert "footstep,x_m,y_m,yaw_rad" in r.stdout  # the closed loop ran and printed its footsteps

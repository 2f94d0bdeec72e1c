"""The distribution installs one namespace: flutterquell.design, .codegen and .harness, and
nothing named design, codegen or harness at the top of site-packages."""
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("wheel")
    # from a copy without the checkout's build/ (setuptools would ship a stale build/lib's files) nor
    # test-output/ (another xdist worker may be writing the report screenshot there meanwhile)
    src = tmp_path_factory.mktemp("src") / "flutterquell"
    shutil.copytree(REPO, src, ignore=shutil.ignore_patterns(".git", "build", "*.egg-info", "__pycache__",
                                                              ".pytest_cache", ".ruff_cache", "test-output"))
    r = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
                        "-w", str(out), str(src)], capture_output=True, text=True, timeout=300)
    if r.returncode != 0:
        pytest.skip(f"cannot build a wheel here: {r.stderr.strip()[-300:]}")
    return next(out.glob("flutterquell-*.whl"))


def test_wheel_holds_only_the_flutterquell_namespace(wheel):
    names = zipfile.ZipFile(wheel).namelist()
    tops = {n.split("/", 1)[0] for n in names}
    assert tops == {"flutterquell", next(t for t in tops if t.endswith(".dist-info"))}, tops
    for sub in ("design", "codegen", "harness"):
        assert f"flutterquell/{sub}/__init__.py" in names
    # every package folder of the checkout's harness (its subpackages too) is in the wheel
    for init in sorted((REPO / "harness").rglob("__init__.py")):
        assert "flutterquell/" + init.relative_to(REPO).as_posix() in names, init
    # the data files each room reads at run time travel with it
    assert "flutterquell/design/cases/paper-single.toml" in names
    assert "flutterquell/codegen/templates/controller.c.j2" in names
    assert "flutterquell/harness/pil/qemu_support/startup.c" in names
    assert "flutterquell/harness/pil/avr_support/avr_main.c" in names
    assert "flutterquell/harness/pil/avr_support/fq_tv_progmem.h" in names
    assert "flutterquell/harness/plant/csrc/fq_plant.c" in names
    assert "flutterquell/harness/fmu/templates/fmi2_law.c.j2" in names


def test_installed_wheel_imports_by_namespace_only(wheel, tmp_path):
    target = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target", str(target), str(wheel)],
                   check=True, capture_output=True, timeout=300)
    code = ("import sys; sys.path.insert(0, sys.argv[1]); import flutterquell.design.case as c, "
            "flutterquell.codegen.render, flutterquell.harness.sil; "
            "assert c.__file__.startswith(sys.argv[1]), c.__file__; "
            # the subpackages find their data folders where the wheel put them
            "from flutterquell.harness.plant import cplant; from flutterquell.harness.fmu import units; "
            "from flutterquell.harness.pil import qemu, avr; "
            "assert all(str(d).startswith(sys.argv[1]) and d.is_dir() for d in "
            "(cplant.CSRC, units.TEMPLATES, qemu.SUPPORT_DIR, avr.SUPPORT_DIR)); "
            "import importlib.util as u; print(u.find_spec('design'), u.find_spec('codegen'))")
    r = subprocess.run([sys.executable, "-c", code, str(target)], capture_output=True, text=True, cwd=tmp_path,
                       timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["None", "None"]

"""One cell of a sweep: one `mspipe run`, its exit code judged by the sweep file."""

import json
import os
import subprocess
import tempfile

_UMASK = os.umask(0)
os.umask(_UMASK)
import time
from pathlib import Path


class CellError(RuntimeError):
    pass


def write_json_atomically(path, value):
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name + ".")
    with os.fdopen(fd, "w") as f:
        json.dump(value, f, indent=1, sort_keys=True)
        f.write("\n")
    os.chmod(tmp, 0o666 & ~_UMASK)  # mkstemp's 0600 is not what a results file should be
    os.replace(tmp, path)


def run_cell(sweep, configuration, seed, run_dir, cell_file, log_file, mspipe, root):
    """Runs the cell into `run_dir`; writes `cell_file` (what ran and how it ended) last.

    Raises CellError naming the log when the exit code is not one the sweep accepts
    or the run left no metrics.json (Snakemake then removes the cell's outputs)."""
    root = Path(root)
    command = [str(mspipe), "run", str(root / configuration.pipeline), "--out", str(run_dir), "--quiet"]
    command += sweep.arguments(configuration, seed)
    Path(log_file).parent.mkdir(parents=True, exist_ok=True)
    t0 = time.monotonic()
    with open(log_file, "w") as log:
        log.write("$ " + " ".join(command) + "\n")
        log.flush()
        try:
            rc = subprocess.run(command, stdout=log, stderr=subprocess.STDOUT, timeout=sweep.timeout_s,
                                cwd=root).returncode
        except subprocess.TimeoutExpired:
            raise CellError(f"{configuration.name} seed {seed}: mspipe ran over timeout_s = {sweep.timeout_s:g} s; "
                            f"see {log_file}") from None
        except OSError as e:
            raise CellError(f"{configuration.name} seed {seed}: cannot run {mspipe}: {e.strerror}") from None
    wall = time.monotonic() - t0
    metrics = Path(run_dir) / "metrics.json"
    if rc not in sweep.accept_exit_codes:
        raise CellError(f"{configuration.name} seed {seed}: mspipe exited {rc} (accepted: "
                        f"{list(sweep.accept_exit_codes)}); see {log_file}")
    if not metrics.is_file():
        raise CellError(f"{configuration.name} seed {seed}: mspipe exited {rc} without {metrics}; see {log_file}")
    write_json_atomically(cell_file, {
        "sweep": sweep.name, "configuration": configuration.name, "pipeline": configuration.pipeline,
        "set": dict(configuration.set), "seed": seed, "exit_code": rc, "wall_s": round(wall, 3),
        "command": command[1:],
    })

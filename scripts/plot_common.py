"""What every figure of scripts/plot.py needs: the run directory's data, the
config it ran, a moving mean, number formats and where the files go.

Kept apart from the figures so that study_report.py and the sweep figures
read runs exactly as plot.py does.
"""

import json
import os
import re

import matplotlib

matplotlib.use("Agg")  # files only: no display needed
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import h5py  # noqa: E402

try:
    import tomllib  # Python 3.11+
except ImportError:  # pragma: no cover
    tomllib = None


def text(value):
    """An HDF5 attribute or string element as str: h5py hands back bytes or str
    depending on how the writer stored it, and an array for a list attribute
    (whose elements are then taken one a line, as varied_keys lists them)."""
    if isinstance(value, np.ndarray):
        return "\n".join(text(v) for v in value.ravel())
    return value.decode() if isinstance(value, bytes) else str(value)


def read_group(group):
    """A group of equal-length datasets as ({name: array}, {name: unit}).

    Variable-length strings (a categorical sweep key) become object arrays of
    str, so that == against a str works element by element."""
    data, units = {}, {}
    for name, dataset in group.items():
        if h5py.check_string_dtype(dataset.dtype) is not None:
            data[name] = np.array(dataset.asstr()[:].tolist(), dtype=object)
        else:
            data[name] = dataset[:]
        units[name] = text(dataset.attrs.get("unit", ""))
    return data, units


class Run:
    """A run directory: its series, the per-period table of the vibration (None
    in files written before it existed), summary and the config it ran."""

    def __init__(self, path):
        self.path = path
        with h5py.File(os.path.join(path, "results.h5"), "r") as f:
            self.series, self.units = read_group(f["series"])
            self.periods = read_group(f["periods"])[0] if "periods" in f else None
            config = f.attrs.get("config", "")
        self.config = parse_config(text(config))
        with open(os.path.join(path, "summary.json")) as f:
            self.summary = json.load(f)
        s = self.series
        # P from any sample: q = sigma_z - P.
        self.pressure = float(np.median(s["sigma_z"] - s["q"]))
        self.vibrated = bool(self.summary.get("vibration", True))

    def vibration(self, key, default):
        return self.config.get("vibration", {}).get(key, default)


def parse_config(text_):
    if tomllib is not None:
        try:
            return tomllib.loads(text_)
        except Exception:  # noqa: BLE001 - fall back to the simple reader
            pass
    config, section = {}, None
    for line in text_.splitlines():
        line = line.split("#", 1)[0].strip()
        if m := re.fullmatch(r"\[(\w+)\]", line):
            section = config.setdefault(m.group(1), {})
        elif (m := re.fullmatch(r"(\w+)\s*=\s*(.+)", line)) and section is not None:
            value = m.group(2).strip()
            try:
                section[m.group(1)] = float(value)
            except ValueError:
                section[m.group(1)] = value.strip('"') if value not in ("true", "false") else value == "true"
    return config


def moving_mean(t, y, window):
    """Trailing mean over (t - window, t]; NaN until a full window is available."""
    c = np.concatenate([[0.0], np.cumsum(y)])
    first = np.searchsorted(t, t - window, side="right")
    i = np.arange(len(t))
    mean = (c[i + 1] - c[first]) / (i + 1 - first)
    mean[t - t[0] < window * (1 - 1e-9)] = np.nan
    return mean


def stage_results(table):
    """A test program's results by stage in a table of cases (sweep-collect's
    `<stage>_phi_B_deg` and `<stage>_recovery_strain` columns), in its order."""
    def in_program_order(names, suffix):
        # "vibration" (the first of its kind), then "vibration_2", ...
        def order(name):
            kind, _, number = name[:-len(suffix)].rpartition("_")
            return (kind, int(number)) if number.isdigit() else (name[:-len(suffix)], 1)
        return sorted(names, key=order)
    angles = [name for name in table if name.endswith("_phi_B_deg")]
    recoveries = [name for name in table if name.endswith("_recovery_strain")]
    return in_program_order(angles, "_phi_B_deg") + in_program_order(recoveries, "_recovery_strain")


def stage_result_label(name):
    """(y label, scale) of a stage result: "φB of vibration 2 (°)", "recovery strain of shear 2 (%)"."""
    if name.endswith("_phi_B_deg"):
        return f"φB of {name[:-len('_phi_B_deg')].replace('_', ' ')} (°)", 1.0
    return f"recovery strain of {name[:-len('_recovery_strain')].replace('_', ' ')} (%)", 100.0


def vibration_samples(run):
    """The samples of the (last) vibration and their time since its start, or
    None when there are too few to draw (a run without vibration). A test
    program's last vibration is the one its point B is of."""
    phase = run.series["phase"]
    during = phase == 3
    if during.sum() < 3:
        return None
    summary = getattr(run, "summary", {})
    program, stages = summary.get("program"), summary.get("stages", {})
    if program and all(name in stages for name in program):
        # Its rows by step: after the stage before it ended, to its own end
        # (two vibrations in a row share their phase).
        ends = np.cumsum([stages[name]["steps"] for name in program])
        k = max(i for i, name in enumerate(program) if name.startswith("vibration"))
        step = run.series["step"]
        during = (step > (ends[k - 1] if k > 0 else 0)) & (step <= ends[k])
    else:
        last = np.flatnonzero(during)[-1]
        first = last
        while first > 0 and phase[first - 1] == 3:
            first -= 1
        during = np.zeros_like(during)
        during[first:last + 1] = True
    t = run.series["t"][during]
    return during, t - t[0]


def value_text(value, unit=""):
    """A parameter value as a person would write it: 4 significant digits, a
    whole number below 10^7 in full (a pressure of 20000 Pa, not 2e+04), a
    string as it is; with its unit unless that is none or "1"."""
    if isinstance(value, (str, bytes)):
        number = text(value)
    elif float(value).is_integer() and abs(value) < 1e7:
        number = str(int(value))
    else:
        number = f"{float(value):.4g}"
    return f"{number} {unit}" if unit not in ("", "1") else number


def labelled(name, unit):
    """'name (unit)'; the unit is left out when a dataset has none (a string key)."""
    return f"{name} ({unit})" if unit else name


class Output:
    """Where figures go: one directory, a file-name prefix (a study's sweep name,
    so that several sweeps share one figures directory) and the files written,
    which plot.py prints and study_report.py links."""

    def __init__(self, directory, prefix=""):
        self.directory = directory
        self.prefix = prefix
        self.written = []

    def names(self):
        """The figure names written (with the prefix, without the extension), in order."""
        return [os.path.splitext(os.path.basename(p))[0] for p in self.written if p.endswith(".png")]


def save(fig, out, name):
    """Both formats: PNG for a report or a code host, SVG for a paper."""
    os.makedirs(out.directory, exist_ok=True)
    fig.tight_layout()
    for ext in ("png", "svg"):
        path = os.path.join(out.directory, f"{out.prefix}{name}.{ext}")
        fig.savefig(path, dpi=150)
        out.written.append(path)
    plt.close(fig)

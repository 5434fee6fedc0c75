"""The one reader of the committed study output (docs/study.md, written by
host_sim/scripts/run-study through host_sim/study/report.py): its tables by
their header names, so that a regenerated study (new rows, new laws) is
read the same way. A renamed column or a missing row raises KeyError: the
docs' check then fails and names what it did not find."""
import re


def _cells(line):
    # split a markdown table row on the '|' that are not escaped as '\|'
    parts = re.split(r"(?<!\\)\|", line.strip())[1:-1]
    return [p.strip().replace("\\|", "|") for p in parts]


def tables(path):
    """[(header cells, [row cells...])] of every table in the file."""
    out, cur = [], None
    with open(path, encoding="utf-8") as f:
        for line in f:
            if not line.startswith("|"):
                cur = None
                continue
            cells = _cells(line)
            if cur is None:
                cur = (cells, [])
                out.append(cur)
            elif not all(re.fullmatch(r"-+", c) for c in cells):
                cur[1].append(cells)
    return out


def table_with(path, first_columns):
    """The rows of the table whose header starts with first_columns, keyed
    by those columns' values, each row a {header: cell}."""
    for header, rows in tables(path):
        if header[:len(first_columns)] == list(first_columns):
            return {tuple(r[:len(first_columns)]): dict(zip(header, r)) for r in rows}
    raise KeyError(f"{path}: no table with the columns {first_columns}")


def number(cell, k=0):
    """The k-th number of a cell such as '13.6 / 18.7', '79.4 %' or '1.03e+03'."""
    return float(re.findall(r"[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?", cell)[k])


class Study:
    def __init__(self, path):
        self.path = path
        # section 3: one row per (scenario, law)
        self.mc = table_with(path, ("scenario", "law"))
        # section 2: one row per mass interval, keyed by its first words
        self.design = {k[0].split(":")[0]: v for k, v in table_with(path, ("interval",)).items()}
        with open(path, encoding="utf-8") as f:
            self.text = f.read()

    def mc_figure(self, scenario, law, column, k=0):
        return number(self.mc[(scenario, law)][column], k)

    def check_v_margin(self, v):
        """The margin `ftsmc-study design --check-v V` printed for V."""
        m = re.search(r"v = %s meets the bound [\d.]+ \(margin ([\d.]+)\)" % re.escape(v), self.text)
        if not m:
            raise KeyError(f"{self.path}: no --check-v {v} line")
        return float(m.group(1))

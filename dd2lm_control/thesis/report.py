"""The report of a rerun: report.md (a section per chapter, the closing note) and rows.json."""
from __future__ import annotations

import json
from collections import Counter
from pathlib import Path

from dd2lm_control.thesis.tasks import CHAPTERS

FIGURES = "figures"   # sub-directory of the report's figures


def _number(x) -> str:
    return f"{x:.4g}"


def values(v, limit: int = 6) -> str:
    """A number or a list for a table cell; long lists shortened (rows.json has them all)."""
    if isinstance(v, list):
        flat = [_number(x) if not isinstance(x, list) else values(x, limit) for x in v]
        if len(flat) > limit:
            return "[" + ", ".join(flat[:limit]) + f", … ({len(flat)} values)]"
        return "[" + ", ".join(flat) + "]"
    return _number(v)


def counts(rows: list[dict]) -> dict:
    """Per chapter and in all: rows, reproduced, differs."""
    c = Counter((r["chapter"], r["verdict"]) for r in rows)
    out = {}
    for key in CHAPTERS:
        n = sum(v for (ch, _), v in c.items() if ch == key)
        if n:
            out[key] = {"rows": n, "reproduced": c[(key, "reproduced")], "differs": c[(key, "differs")]}
    total = len(rows)
    good = sum(1 for r in rows if r["verdict"] == "reproduced")
    out["all"] = {"rows": total, "reproduced": good, "differs": total - good}
    return out


def _cell(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def markdown(rows: list[dict], errors: list[tuple[str, str]], wall_s: float, jobs: int) -> str:
    """report.md: per chapter a table of rows and the reasons of those that differ."""
    n = counts(rows)
    intro = ("`dd2lm thesis` reran the thesis's tables and figures (D. W. Roberts, *Bond Graph Model "
             "Based Control of Robotic Manipulators*, Glasgow, 1993) on the project's models and "
             "simulated arm, under the thesis preset where the thesis ran the arm "
             "(docs/thesis.md). Each row gives the thesis's number, ours, the tolerance that decides "
             "between them and, where they differ, the cause.")
    tally = (f"{n['all']['rows']} rows: {n['all']['reproduced']} reproduced, {n['all']['differs']} "
             f"differ ({100 * n['all']['reproduced'] / max(n['all']['rows'], 1):.0f} % reproduced); "
             f"{wall_s:.0f} s with {jobs} process{'es' if jobs > 1 else ''}.")
    lines = ["# The thesis rerun", "", intro, "", tally, ""]
    for key, heading in CHAPTERS.items():
        mine = [r for r in rows if r["chapter"] == key]
        if not mine:
            continue
        lines += [f"## {heading}", "",
                  "| row | source | quantity | thesis | ours | tolerance | verdict | figure |",
                  "|---|---|---|---|---|---|---|---|"]
        for r in mine:
            unit = f" {r['unit']}" if r.get("unit") else ""
            fig = ""
            if r.get("thesis_figure"):
                fig = r["thesis_figure"]
            if r.get("figure"):
                links = ", ".join(f"[{f.strip()}]({FIGURES}/{f.strip()})" for f in r["figure"].split(","))
                fig = f"{fig}: ours {links}" if fig else f"ours {links}"
            verdict = "reproduced" if r["verdict"] == "reproduced" else "**differs**"
            lines.append(f"| `{r['id']}` | {r['source']} | {_cell(r['quantity'])} | {values(r['thesis'])}"
                         f"{unit} | {values(r['project'])}{unit} | {_cell(r['tolerance'])} | {verdict} "
                         f"| {_cell(fig)} |")
        lines.append("")
        for r in mine:
            if r["verdict"] == "differs":
                lines.append(f"- `{r['id']}` differs: {r['reason']}")
            if r.get("note"):
                lines.append(f"- `{r['id']}`: {r['note']}")
            if r.get("beside"):
                lines.append(f"- beside `{r['id']}`: {r['beside']}")
        lines.append("")
    lines += ["## Closing note", "", "| chapter | rows | reproduced | differs |", "|---|---|---|---|"]
    for key, c in n.items():
        name = "all" if key == "all" else CHAPTERS[key].split(":")[0]
        lines.append(f"| {name} | {c['rows']} | {c['reproduced']} | {c['differs']} |")
    lines += ["", "The rows that differ:", ""]
    lines += [f"- `{r['id']}` ({r['source']}): {r['reason']}" for r in rows if r["verdict"] == "differs"]
    if errors:
        lines += ["", "## Tasks that failed", ""]
        lines += [f"- `{name}`:\n\n```\n{error}\n```" for name, error in errors]
    return "\n".join(lines) + "\n"


def write(out_dir: Path, rows: list[dict], errors, wall_s: float, jobs: int) -> list[Path]:
    """Write report.md and rows.json into ``out_dir`` (the figures are already in figures/)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    md = out_dir / "report.md"
    md.write_text(markdown(rows, errors, wall_s, jobs))
    js = out_dir / "rows.json"
    js.write_text(json.dumps({"rows": rows}, indent=1, ensure_ascii=False) + "\n")
    return [md, js]

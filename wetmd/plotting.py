"""Figures: matplotlib on the Agg backend (no display), loaded only when a figure is drawn."""

from __future__ import annotations

from pathlib import Path


def pyplot():
    """matplotlib.pyplot with the Agg backend."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


class FigureLog:
    """Saves figures into a folder and remembers (file name, caption) for a Markdown report."""

    def __init__(self, folder: str | Path):
        self.folder = Path(folder)
        self.drawn: list[tuple[str, str]] = []

    def save(self, fig, name: str, caption: str) -> None:
        fig.tight_layout()
        fig.savefig(self.folder / name, dpi=110)
        pyplot().close(fig)
        self.drawn.append((name, caption))

    def markdown(self) -> list[str]:
        lines = []
        for name, caption in self.drawn:
            lines += [f"## {caption}", "", f"![{caption}]({name})", ""]
        return lines

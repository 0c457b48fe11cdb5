"""Figures: matplotlib on the Agg backend (no display), loaded only when a figure is drawn."""

from __future__ import annotations

from pathlib import Path


def pyplot():
    """matplotlib.pyplot with the Agg backend."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plain_log_ticks(axis) -> None:
    """Ticks at 1, 2 and 5 per decade on the log `axis` (``ax.xaxis``), labelled as plain
    numbers (0.1, 0.2, 0.5, 1, ...), without minor labels."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    axis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
    axis.set_major_formatter(FuncFormatter(lambda value, _: f"{value:g}"))
    axis.set_minor_formatter(NullFormatter())


def empty_panel(ax, why: str) -> None:
    """A panel with nothing to plot: no ticks or tick labels, `why` written in its middle."""
    ax.tick_params(which="both", bottom=False, left=False, labelbottom=False, labelleft=False)
    ax.text(0.5, 0.5, why, ha="center", va="center", transform=ax.transAxes, fontsize=8, wrap=True)


CAPTION_FONT_SIZE = 7.5
"""[pt] of the caption printed beneath a figure."""
CAPTION_CHARS_PER_INCH = 17
"""Characters of caption per inch of figure width (wrapping at CAPTION_FONT_SIZE)."""
CAPTION_LINE_INCHES = 0.16
"""[inch] of figure height per caption line."""


class FigureLog:
    """Saves figures into a folder and remembers (file name, caption) for a Markdown report."""

    def __init__(self, folder: str | Path):
        self.folder = Path(folder)
        self.drawn: list[tuple[str, str]] = []
        self.skipped: list[tuple[str, str]] = []

    def skip(self, name: str, why: str) -> None:
        """Remember that figure `name` was not drawn, and why (nothing to show: no empty axes)."""
        self.skipped.append((name, why))

    def save(self, fig, name: str, caption: str) -> None:
        """Write `fig` as `name` with `caption` printed beneath its axes (a figure read on its
        own says what it shows) and remember both for `markdown`."""
        import textwrap

        width, height = fig.get_size_inches()
        lines = textwrap.wrap(caption, width=int(CAPTION_CHARS_PER_INCH * width))
        extra = CAPTION_LINE_INCHES * (len(lines) + 0.5)
        fig.set_size_inches(width, height + extra)
        fig.tight_layout(rect=(0, extra / (height + extra), 1, 1))
        fig.text(0.01, 0.5 * CAPTION_LINE_INCHES / (height + extra), "\n".join(lines), fontsize=CAPTION_FONT_SIZE,
                 va="bottom", ha="left")
        fig.savefig(self.folder / name, dpi=110)
        pyplot().close(fig)
        self.drawn.append((name, caption))

    def markdown(self) -> list[str]:
        lines = []
        for name, caption in self.drawn:
            lines += [f"## {caption}", "", f"![{caption}]({name})", ""]
        for name, why in self.skipped:
            lines += [f"{name}: not drawn: {why}.", ""]
        return lines

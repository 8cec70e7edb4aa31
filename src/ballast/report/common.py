"""What every page of the report shares: plotly (its extra), the style, a figure's HTML."""

from __future__ import annotations

from ..exceptions import MissingExtraError

__all__ = ["STYLE", "document", "figure_html", "require_plotly"]


def require_plotly():
    try:
        import plotly
    except ImportError:  # pragma: no cover - depends on the environment
        raise MissingExtraError("ballast report needs plotly: pip install 'ballast[report]'") \
            from None
    return plotly


STYLE = """body{font-family:system-ui,sans-serif;margin:1.5em;max-width:1200px;color:#222}
table{border-collapse:collapse;margin:0.5em 0 1.5em}th,td{border:1px solid #ccc;padding:3px 8px;
text-align:left;font-size:13px}th{background:#f4f4f4}h1{font-size:1.5em}h2{font-size:1.2em;
margin-top:1.5em}.ok{color:#2ca02c}.bad{color:#d62728}"""


def figure_html(fig, div_id: str, **options) -> str:
    """A plotly figure as a ``<div>`` (plotly.js is inlined once per page, by
    :func:`document`); ``options`` go to ``plotly.io.to_html`` (``auto_play``)."""
    import plotly.io as pio

    return pio.to_html(fig, include_plotlyjs=False, full_html=False, div_id=div_id,
                       config={"displaylogo": False, "responsive": True}, **options)


def document(title: str, body: str) -> str:
    """A whole self-contained page: ``<title>ballast: title</title>``, the style and plotly.js
    inlined, ``<h1>ballast: title</h1>`` and ``body``."""
    import html

    plotly = require_plotly()
    title = html.escape(title)
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>ballast: {title}</title>
<style>{STYLE}</style>
<script>{plotly.offline.get_plotlyjs()}</script></head>
<body>
<h1>ballast: {title}</h1>
{body}
</body></html>
"""

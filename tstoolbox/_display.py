"""Rich display in notebooks (issue 26 item 6): the HTML that Jupyter shows for a model, a design
and a simulation result (their ``_repr_html_``).

One small builder for all three: a titled table of key fields, then optional preformatted text
(a ``summary()``) and a list of warnings. Every piece of text (names, values, summaries) is
escaped with `html.escape`, so a premise or state named ``"<b>"`` shows as typed and cannot
inject markup. The output is one ``<div>`` of well-formed markup (every element closed), so it
is valid HTML and parses as XML too (the tests check both).
"""

from __future__ import annotations

import html
from collections.abc import Iterable, Sequence

__all__ = ["html_card"]

_STYLE_TABLE = "border-collapse: collapse; text-align: left;"
_STYLE_CELL = "padding: 1px 8px; text-align: left; vertical-align: top;"
_STYLE_PRE = "white-space: pre-wrap; overflow-wrap: anywhere;"  # long summary lines wrap


def _e(text: object) -> str:
    return html.escape(str(text), quote=True)


def html_card(
    title: str,
    rows: Iterable[tuple[str, object]],
    *,
    subtitle: str | None = None,
    text: str | None = None,
    text_label: str = "summary",
    warnings: Sequence[str] = (),
) -> str:
    """A titled card: a table of ``(field, value)`` rows, then ``text`` in a ``<pre>`` (inside a
    ``<details>`` labelled ``text_label``, open) and ``warnings`` as a list.

    Parameters
    ----------
    title : str
        The object's type name (shown bold).
    rows : iterable of (str, object)
        Field names and values (values shown with ``str``).
    subtitle : str, optional
        A short verdict next to the title (e.g. the status).
    text : str, optional
        Preformatted text, e.g. ``summary()``.
    text_label : str
    warnings : sequence of str

    Returns
    -------
    str
        One ``<div>`` element, every piece of text escaped.

    Examples
    --------
    >>> html_card("Thing", [("name", "<b>")], subtitle="ok")
    '<div class="tstoolbox-repr"><p><strong>Thing</strong> <em>ok</em></p><table style="border-collapse: collapse; text-align: left;"><tbody><tr><th style="padding: 1px 8px; text-align: left; vertical-align: top;">name</th><td style="padding: 1px 8px; text-align: left; vertical-align: top;">&lt;b&gt;</td></tr></tbody></table></div>'
    """
    out = ['<div class="tstoolbox-repr">', f"<p><strong>{_e(title)}</strong>"]
    if subtitle:
        out.append(f" <em>{_e(subtitle)}</em>")
    out.append("</p>")
    body = [f'<tr><th style="{_STYLE_CELL}">{_e(k)}</th><td style="{_STYLE_CELL}">{_e(v)}</td></tr>'
            for k, v in rows]
    if body:
        out.append(f'<table style="{_STYLE_TABLE}"><tbody>{"".join(body)}</tbody></table>')
    if warnings:
        items = "".join(f"<li>{_e(w)}</li>" for w in warnings)
        out.append(f"<p><strong>Warnings</strong> (fragile result)</p><ul>{items}</ul>")
    if text:
        out.append(f'<details open="open"><summary>{_e(text_label)}</summary>'
                   f'<pre style="{_STYLE_PRE}">{_e(text)}</pre></details>')
    out.append("</div>")
    return "".join(out)

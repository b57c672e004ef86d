"""SVG documents that would make the parser do unbounded work are refused at once."""

from __future__ import annotations

import pytest

from graspcore.errors import ContourError
from graspcore.formats import parse_contour

SVG = '<svg xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink">{}</svg>'


def _fan_out(levels: int, width: int) -> bytes:
    defs = '<g id="f0"><circle r="1"/></g>' + "".join(
        f'<g id="f{i}">' + f'<use href="#f{i - 1}"/>' * width + "</g>" for i in range(1, levels + 1)
    )
    return SVG.format(f'<defs>{defs}</defs><use href="#f{levels}"/>').encode()


@pytest.mark.timeout(20)
@pytest.mark.parametrize("levels", [8, 40])
def test_use_fan_out_is_refused(levels: int) -> None:
    # 8 levels of 4 <use> each (770 bytes) took 42 s and 800 MB before the expansion count
    with pytest.raises(ContourError, match="expand to too many elements"):
        parse_contour(_fan_out(levels, 4))


@pytest.mark.timeout(20)
def test_small_use_trees_still_work() -> None:
    assert parse_contour(_fan_out(3, 3)).n_pieces >= 4


@pytest.mark.timeout(20)
@pytest.mark.parametrize(
    "body",
    [
        '<g id="a"><use xlink:href="#a"/><circle r="5"/></g>',
        '<g id="a"><use href="#b"/></g><g id="b"><use href="#a"/></g><circle r="3"/>',
        '<use id="u" href="#u"/><circle r="3"/>',
    ],
)
def test_use_loops_are_refused(body: str) -> None:
    with pytest.raises(ContourError, match="loop"):
        parse_contour(SVG.format(body).encode())


@pytest.mark.timeout(20)
def test_too_many_elements_are_refused_before_parsing() -> None:
    with pytest.raises(ContourError, match="too many elements"):
        parse_contour(SVG.format("<g/>" * 250_000 + '<circle r="5"/>').encode())


@pytest.mark.timeout(20)
def test_deep_nesting_is_refused_with_a_reason() -> None:
    with pytest.raises(ContourError) as info:
        parse_contour(SVG.format("<g>" * 20_000 + '<circle r="5"/>' + "</g>" * 20_000).encode())
    assert "\n" not in str(info.value)

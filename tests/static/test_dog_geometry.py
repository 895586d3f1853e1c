"""Where things are drawn, read from the DOM at 1280x800, 390x844 (touch) and 844x390 (touch).

The dog must be painted inside the cell the API names, in every trial of every condition
and in the examples; rows and columns are all one size; the slider's labelled ticks give
their own value when tapped; the judged move stays visible; a trial fits on a phone.
"""

from __future__ import annotations

import pytest

from server.core.config import Settings
from study.dog.protocol import Protocol
from tests.conftest import ADMIN_TOKEN, LiveServer
from tests.static.conftest import SIZES
from tests.static.pages import (
    answer_everything,
    pass_check,
    served_trials,
    shot,
    start,
    wait_for_turn,
    wait_until,
)

pytestmark = [pytest.mark.browser, pytest.mark.slow]

GEOMETRY = """(slot) => {
  const grid = document.querySelector(slot + ' .grid');
  const cells = [...grid.querySelectorAll('[data-cell]')].map((c) => c.getBoundingClientRect());
  const spread = (xs) => Math.max(...xs) - Math.min(...xs);
  const dog = grid.querySelector('.dog');
  const at = dog.dataset.at;
  const painted = dog.querySelector('svg').getBoundingClientRect();
  const cell = grid.querySelector(`[data-cell="${at}"]`).getBoundingClientRect();
  const inside = painted.left >= cell.left - 0.5 && painted.right <= cell.right + 0.5
              && painted.top >= cell.top - 0.5 && painted.bottom <= cell.bottom + 0.5;
  return {at, inside, heights: spread(cells.map((r) => r.height)), widths: spread(cells.map((r) => r.width)),
          painted: [painted.left, painted.top, painted.width, painted.height], cell: [cell.left, cell.top, cell.width, cell.height]};
}"""

FITS = """() => {
  const submit = document.querySelector('#submit').getBoundingClientRect();
  return {scroll: document.documentElement.scrollHeight - innerHeight, submitBottom: submit.bottom - innerHeight, y: scrollY};
}"""

# Watches the examples: which figures play at once, and where each dog stands whenever it is still.
SAMPLER = """() => {
  window.samples = [];
  window.sampler = setInterval(() => {
    const playing = [...document.querySelectorAll('#examples .example[data-playing]')].map((f) => f.dataset.example);
    const misplaced = [];
    for (const f of document.querySelectorAll('#examples .example')) {
      const grid = f.querySelector('.grid');
      if (grid.hasAttribute('data-moving')) continue;
      const dog = grid.querySelector('.dog');
      const p = dog.querySelector('svg').getBoundingClientRect();
      const c = grid.querySelector(`[data-cell="${dog.dataset.at}"]`).getBoundingClientRect();
      if (p.left < c.left - 0.5 || p.right > c.right + 0.5 || p.top < c.top - 0.5 || p.bottom > c.bottom + 0.5) misplaced.push(f.dataset.example);
    }
    window.samples.push({playing, misplaced});
  }, 25);
}"""


@pytest.fixture
def fresh_site(tmp_path):
    with LiveServer(Settings(database_url=f"sqlite:///{tmp_path / 'g.db'}", admin_token=ADMIN_TOKEN)) as server:
        yield server


def _check_examples(page) -> None:
    """Call with the sampler already running (it must see the examples from their first move)."""
    order = page.evaluate("[...document.querySelectorAll('#examples .example')].map((f) => f.dataset.example)")
    wait_until(page,  # the last example has played, and nothing plays any more
          "(last) => window.samples.some((s) => s.playing.includes(last))"
          " && document.querySelectorAll('#examples [data-playing]').length === 0", arg=order[-1], timeout=60000)
    samples = page.evaluate("clearInterval(window.sampler), window.samples")
    assert max(len(s["playing"]) for s in samples) == 1  # one at a time
    seen = [s["playing"][0] for s in samples if s["playing"]]
    assert [n for i, n in enumerate(seen) if i == 0 or seen[i - 1] != n] == order  # in order, each once
    assert [s for s in samples if s["misplaced"]] == []
    for slot in ("#examples .example:nth-child(1)", "#examples .example:nth-child(3)"):
        g = page.evaluate(GEOMETRY, slot)
        assert g["heights"] < 0.6 and g["widths"] < 0.6, g


@pytest.mark.parametrize("size", SIZES)
def test_the_dog_stands_on_the_named_cell_in_every_trial_and_example(fresh_site, new_page, size):
    """Item 1 (and 5): every condition, every trial, the examples, at each size; no trial needs a scroll."""
    conditions = set()
    options = SIZES[size]
    for n in range(len(Protocol().conditions)):
        page = new_page(**options)
        trials = served_trials(page)
        page.goto(f"{fresh_site.url}/study/")
        page.click("#consent")
        g = page.evaluate(GEOMETRY, '[data-grid="instructions"]')
        assert g["heights"] < 0.6 and g["widths"] < 0.6, g  # 63/21/21 px rows before
        page.click("#instructions-next")
        if n == 0:
            page.evaluate(SAMPLER)  # before the check is passed: the examples start at once after it
        pass_check(page)
        if n == 0:
            _check_examples(page)
        page.click("#screen-examples [data-next]")
        page.click("#screen-tutorial-intro [data-next]")
        def looks_right(page) -> None:  # every trial, before it is answered
            trial = trials[-1]
            g = page.evaluate(GEOMETRY, '[data-grid="trial"]')
            where = f"{size}, {trial['phase']} episode {trial['episode']} step {trial['step']}: {g}"
            assert g["at"] == ",".join(map(str, trial["next_state"])), where
            assert g["inside"], where
            assert g["heights"] < 0.6 and g["widths"] < 0.6, where
            fits = page.evaluate(FITS)
            assert fits["submitBottom"] <= 0 and fits["scroll"] <= 0 and fits["y"] == 0, (where, fits)
            if trial["index"] == 6:
                shot(page, f"trial-{size}-{n}", full_page=False)

        answer_everything(page, move=looks_right)
        conditions.add(page.evaluate("JSON.parse(localStorage.getItem('coachlab:direct:direct')).condition"))
        page.context.close()
    assert conditions == set(Protocol().conditions)


def _tap(page, x: float, y: float) -> None:
    if page.size == "desktop":
        page.mouse.click(x, y)
    else:
        page.touchscreen.tap(x, y)


def _first_trial(page, site) -> None:
    page.goto(f"{site.url}/study/")
    start(page)
    assert wait_for_turn(page) == "answer"


def test_each_labelled_tick_gives_its_value(site, sized_page):
    """Item 2: labels in numeric order, taps on a label or on the track at its tick give its value."""
    page = sized_page
    _first_trial(page, site)
    ticks = page.evaluate("""() => [...document.querySelectorAll('#ticks li')].map((li) => {
        const label = li.getBoundingClientRect(), mark = li.querySelector('.tick-mark').getBoundingClientRect();
        return {value: Number(li.dataset.value), label: [label.left, label.top, label.right, label.bottom],
                mark: mark.left + mark.width / 2};
    })""")
    assert [t["value"] for t in ticks] == [-50, -25, 0, 25, 50]
    card = page.locator("#screen-trial").bounding_box()
    for t in ticks:  # no label sticks out of its card
        assert card["x"] <= t["label"][0] and t["label"][2] <= card["x"] + card["width"], t
    slider = page.locator("#slider").bounding_box()
    thumb = page.evaluate("parseFloat(getComputedStyle(document.querySelector('#slider'), '::-webkit-slider-thumb').width)")
    at_rest = slider["x"] + thumb / 2 + 0.5 * (slider["width"] - thumb)  # the thumb's centre at 0
    zero = next(t for t in ticks if t["value"] == 0)
    assert abs(at_rest - zero["mark"]) <= 1, (at_rest, zero)
    value = lambda: page.evaluate("Number(document.querySelector('#slider').value)")
    for t in ticks:
        left, top, right, bottom = t["label"]
        _tap(page, (left + right) / 2, (top + bottom) / 2)
        assert value() == t["value"], (page.size, t)
        assert page.inner_text("#slider-value").startswith(f"{'+' if t['value'] > 0 else ''}{t['value']} · ")
        _tap(page, t["mark"], slider["y"] + slider["height"] / 2)
        assert abs(value() - t["value"]) <= 1, (page.size, t, value())
    page.focus("#slider")
    page.keyboard.press("End")
    assert page.inner_text("#slider-value") == "+50 · treat"
    page.keyboard.press("Home")
    for _ in range(6):
        page.keyboard.press("PageUp")
    for _ in range(2):
        page.keyboard.press("ArrowRight")
    assert page.inner_text("#slider-value") == "+12 · near “do nothing”"
    shot(page, f"slider-{page.size}", full_page=False)


ARROW = """() => {
  const grid = document.querySelector('[data-grid="trial"] .grid');
  const box = grid.querySelector('.move-arrow');
  const line = box.querySelector('.arrow-line');
  const ends = [['x1', 'y1'], ['x2', 'y2']].map(([x, y]) => {
    const p = box.createSVGPoint();
    p.x = Number(line.getAttribute(x));
    p.y = Number(line.getAttribute(y));
    const s = p.matrixTransform(line.getScreenCTM());
    const cell = document.elementsFromPoint(s.x, s.y).find((e) => e.dataset && e.dataset.cell);
    return cell ? cell.dataset.cell : null;
  });
  const rgb = (c) => c.match(/[\\d.]+/g).slice(0, 3).map(Number);
  const lum = ([r, g, b]) => [r, g, b].map((v) => { v /= 255; return v <= 0.03928 ? v / 12.92 : ((v + 0.055) / 1.055) ** 2.4; })
                                     .reduce((a, v, i) => a + v * [0.2126, 0.7152, 0.0722][i], 0);
  const contrast = (a, b) => { const [h, l] = [lum(a), lum(b)].sort((x, y) => y - x); return (h + 0.05) / (l + 0.05); };
  const stroke = rgb(getComputedStyle(line).stroke);
  const green = rgb(getComputedStyle(grid.querySelector('.cell.green')).backgroundColor);
  const plain = rgb(getComputedStyle(grid.querySelector('.cell:not(.green):not(.goal)')).backgroundColor);
  const text = document.querySelector('#move-text').getBoundingClientRect();
  return {shown: !box.hasAttribute('hidden') && box.getBoundingClientRect().width > 0, ends,
          onGreen: contrast(stroke, green), onCell: contrast(stroke, plain), textHeight: text.height,
          moving: grid.hasAttribute('data-moving'), at: grid.querySelector('.dog').dataset.at};
}"""


@pytest.mark.parametrize("size", SIZES)
def test_the_judged_move_stays_visible_and_can_be_replayed(site, new_page, size):
    """Item 4: an arrow from the old cell to the new (contrasting on green) until Submit, the move in words, a replay."""
    options = SIZES[size]
    page = new_page(**options, reduced_motion="no-preference")
    trials = served_trials(page)
    _first_trial(page, site)
    for _ in range(3):  # the practice: up, right, down
        assert wait_for_turn(page) == "answer"
        t = trials[-1]
        page.wait_for_timeout(1200)  # long after the animation
        a = page.evaluate(ARROW)
        assert a["shown"] and a["ends"] == [",".join(map(str, t["state"])), ",".join(map(str, t["next_state"]))], (size, a)
        assert a["onGreen"] >= 3 and a["onCell"] >= 3, a
        assert a["textHeight"] > 10 and page.inner_text("#move-text").startswith(f"The dog moved {t['action']}")
        replaying = page.evaluate("""() => {  // click and look in the same task: no race with the replay's end
            document.querySelector('#replay-move').click();
            const grid = document.querySelector('[data-grid="trial"] .grid');
            return {moving: grid.hasAttribute('data-moving'), hidden: grid.querySelector('.move-arrow').hasAttribute('hidden')};
        }""")
        assert replaying == {"moving": True, "hidden": True}  # the move plays again...
        wait_until(page, "!document.querySelector('[data-grid=\"trial\"] .grid').hasAttribute('data-moving')")
        again = page.evaluate(ARROW)
        assert again["shown"] and again["at"] == ",".join(map(str, t["next_state"]))  # ...and ends where it did
        page.click("#submit")
        wait_until(page, "document.body.dataset.awaiting !== 'answer'")
    page.context.close()

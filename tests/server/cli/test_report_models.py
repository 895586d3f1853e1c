"""`coachlab report --models` on synthetic exports: the generating model wins, a pilot says its evidence is weak.

Each crowd is simulated offline by tests/factories.synthetic_export with the
simulator's people and slider noise; the report reads it as it reads `coachlab export`.
Only the improving condition shows a person's history changing the feedback on many
trials (steady's belief matches what it sees; degrading differs on one or two moves),
so "most participants" is asserted where the protocol can tell the models apart.
"""

import json

import pytest

from server.cli import main
from tests.factories import synthetic_export

KINDS = ("policy-dependent", "policy-independent", "reward", "constant")
MODELS = ("task", "policy-dependent", "reward", "constant")


@pytest.fixture(scope="module")
def reports(tmp_path_factory):
    out = {}
    for i, kind in enumerate(KINDS):
        folder = synthetic_export(tmp_path_factory.mktemp(kind), kind=kind, participants=90, seed=10 + i)
        result = folder / "out"
        reps = "3" if kind in ("policy-dependent", "policy-independent") else "0"  # the bootstrap is slow
        assert main(["report", "--csv", str(folder / "responses.csv"), "--participants",
                     str(folder / "participants.csv"), "--models", "--models-bootstrap", reps, "--cohort", "synthetic",
                     "--out", str(result)]) == 0
        out[kind] = json.loads((result / "report.json").read_text())["models"]
    return out


def _best(models, condition=None):
    return [p["best"] for p in models["per_participant"] if condition in (None, p["condition"])]


@pytest.mark.slow
def test_a_policy_dependent_crowd_is_found_policy_dependent(reports):
    pd = reports["policy-dependent"]
    assert pd["pooled_lrt"]["pvalue"] < 1e-6 and pd["pooled_lrt"]["df"] == 1
    assert pd["pooled_lrt"]["bootstrap"]["reps"] == 3 and pd["pooled_lrt"]["pvalue_asymptotic"] < pd["pooled_lrt"]["pvalue"]
    improving = _best(pd, "improving")
    assert improving.count("policy-dependent") > len(improving) / 2
    assert pd["share_best"]["policy-dependent"] > 2 * reports["policy-independent"]["share_best"]["policy-dependent"]
    assert pd["share_best"]["reward"] + pd["share_best"]["constant"] < 0.1


@pytest.mark.slow
def test_a_policy_independent_crowd_is_not(reports):
    pi = reports["policy-independent"]
    assert pi["pooled_lrt"]["pvalue"] > 0.05
    assert pi["evidence_weak"] is True
    assert max(pi["share_best"], key=pi["share_best"].get) == "task"
    improving = _best(pi, "improving")
    assert improving.count("policy-dependent") < len(improving) / 2


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["reward", "constant"])
def test_reward_and_constant_crowds_are_recognised(reports, kind):
    assert reports[kind]["share_best"][kind] > 0.5, reports[kind]["share_best"]


@pytest.mark.slow
def test_json_has_the_documented_shape(reports):
    models = reports["policy-dependent"]
    json.dumps(models, allow_nan=False)
    assert len(models["per_participant"]) == 90
    row = models["per_participant"][0]
    assert {"participant_id", "best", "aic"} <= set(row)
    assert set(row["aic"]) == set(MODELS) and row["best"] == min(row["aic"], key=row["aic"].get)
    assert set(models["share_best"]) == set(MODELS) and sum(models["share_best"].values()) == pytest.approx(1)
    assert {"statistic", "df", "pvalue"} <= set(models["pooled_lrt"])


@pytest.mark.slow
def test_a_ten_person_pilot_runs_and_says_the_evidence_is_weak(tmp_path, capsys):
    folder = synthetic_export(tmp_path, kind="policy-dependent", participants=10, seed=3)
    out = tmp_path / "out"
    assert main(["report", "--csv", str(folder / "responses.csv"), "--participants",
                 str(folder / "participants.csv"), "--models", "--cohort", "synthetic", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "# Which feedback model explains each participant" in printed
    assert "The evidence is weak: with N = 10" in printed or "The evidence is weak: the pooled test" in printed
    assert (out / "feedback_models.png").read_bytes().startswith(b"\x89PNG")
    assert (out / "feedback_models.svg").exists()
    page = (out / "report.html").read_text()
    assert "Which feedback model explains each participant" in page and page.count("data:image/png;base64,") == 2
    data = json.loads((out / "report.json").read_text())
    assert data["models"]["evidence_weak"] is True and len(data["models"]["per_participant"]) == 10


def test_models_needs_the_trial_columns(tmp_path, capsys):
    folder = synthetic_export(tmp_path, participants=6, seed=1)
    lines = (folder / "responses.csv").read_text().splitlines()
    header = lines[0].split(",")
    keep = [i for i, name in enumerate(header) if name not in ("state_x", "state_y")]
    (folder / "responses.csv").write_text("\n".join(",".join(line.split(",")[i] for i in keep) for line in lines))
    assert main(["report", "--csv", str(folder / "responses.csv"), "--models", "--cohort", "synthetic"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "missing column 'state_x', 'state_y'" in err


@pytest.mark.browser
@pytest.mark.slow
@pytest.mark.parametrize("width, height", [(1280, 800), (390, 844)])
def test_the_report_page_with_models_fits_a_phone(tmp_path, chromium, width, height):
    """Real Chromium: the models' section is on the page, its figure fits the width, and
    its wide table scrolls inside its box instead of widening the page."""
    from playwright.sync_api import sync_playwright

    from tests.conftest import CHROMIUM_FLAGS

    folder = synthetic_export(tmp_path, participants=12, seed=2)
    assert main(["report", "--csv", str(folder / "responses.csv"), "--models", "--cohort", "synthetic",
                 "--out", str(tmp_path / "out")]) == 0
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=chromium, args=CHROMIUM_FLAGS)
        page = browser.new_page(viewport={"width": width, "height": height})
        page.goto((tmp_path / "out" / "report.html").as_uri())
        geometry = page.evaluate("""() => {
            const img = [...document.images].find(i => i.alt.startsWith('Per participant'));
            const table = [...document.querySelectorAll('h2')].find(h => h.textContent.startsWith('Feedback models per'))
                .nextElementSibling;
            return {page: document.documentElement.scrollWidth, view: window.innerWidth,
                    img: img.getBoundingClientRect().right, loaded: img.naturalWidth > 0,
                    box: table.getBoundingClientRect().right, inner: table.scrollWidth, outer: table.clientWidth};
        }""")
        browser.close()
    assert geometry["page"] <= geometry["view"] and geometry["loaded"]
    assert geometry["img"] <= geometry["view"] and geometry["box"] <= geometry["view"]
    if width < 600:
        assert geometry["inner"] > geometry["outer"]  # the table scrolls in its box


@pytest.mark.parametrize("extra, says", [(["--models-bootstrap", "5"], "--models-bootstrap goes with --models"),
                                         (["--models", "--models-bootstrap", "-1"], "between 0 and 999, not -1")])
def test_bad_bootstrap_settings_exit_2(tmp_path, capsys, extra, says):
    folder = synthetic_export(tmp_path, participants=6, seed=1)
    assert main(["report", "--csv", str(folder / "responses.csv"), "--cohort", "synthetic", *extra]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and says in err

"""analysis.stats against numbers produced by R 4.2.2 (Debian r-base-core).

The data sets below have ties, zeros and ties between |positive| and |negative|
values. Expected values were printed with sprintf("%.17g") by this R script
(R is not needed to run the tests):

    f <- function(v) sprintf("%.17g", v)
    # Wilcoxon signed rank, for alternative in "two.sided", "greater", "less":
    wilcox.test(x, mu = 0, alternative = a, exact = FALSE, correct = FALSE)  # $statistic (V), $p.value
    # z, which wilcox.test does not return, from R's own p on its smaller tail:
    pl <- wilcox.test(x, mu = 0, alternative = "less", exact = FALSE, correct = FALSE)$p.value
    pg <- wilcox.test(x, mu = 0, alternative = "greater", exact = FALSE, correct = FALSE)$p.value
    if (pl < 0.5) qnorm(pl) else -qnorm(pg)
    # Kruskal-Wallis:
    kruskal.test(list(improving = ..., steady = ..., degrading = ...))  # $statistic, $parameter, $p.value
    # Mann-Whitney, two-sided, for (a, b) in (imp, ste), (imp, deg), (ste, deg):
    wilcox.test(a, b, exact = FALSE, correct = FALSE)  # $statistic (W), $p.value
    # z as above, from alternative = "less" / "greater" of wilcox.test(a, b, ...)
    p.adjust(c(p1, p2, p3), "bonferroni")
"""

import math

import pytest

from analysis.stats import (
    bonferroni,
    kruskal_wallis,
    mann_whitney,
    wilcoxon_signed_rank,
)

SETS = {
    "A": {
        "improving": [24, 30, -10, 0, 50, 25, 24, -25, 10, 0, 35, 24, -5, 40, 15],
        "steady": [-23.5, -30, 0, -25, -50, 10, -25, -10, -40, -25, 5, -15, 0, -35],
        "degrading": [-18, -20, 0, -25, 15, -18, -30, -5, 0, -10, -40, 20, -18],
    },
    "B": {
        "improving": [25, 25, 0, 0, 50, -25, 25, 0, 25, 50, -50, 25],
        "steady": [-25, -25, 0, 0, 0, -50, 25, -25, -25, 0, -50],
        "degrading": [0, -25, 0, 25, -25, -25, 0, 0, 50, -50, -25, 0, -25],
    },
    "C": {
        "improving": [3.5, -3.5, 12.25, 0, 7, 7, -1, 0.5, 12.25, 20],
        "steady": [-7, 7, -3.5, 0, -12.25, -20, -0.5, -7],
        "degrading": [-1, 1, -2, 2, -3, 0, -7, -7, 3.5, -12.25, 0],
    },
    # D: the measure of a real `coachlab crowd --participants 90` run (policy-dependent),
    # exported with `coachlab export`: snapped and clipped slider values, many ties, zeros.
    "D": {
        "improving": [25, 40, -5, 33, 25, 3, 40, 12, 13, 0, 15, 0, 33, 22, 29, -1, 31, 27, 24, 36, 29, 17, -2,
                      25, 0, 36, 25, 0, 19, 0],
        "steady": [-13, -2, -34, -5, -12, -17, -8, -12, -15, 0, -21, -18, -36, -50, -16, 3, -13, 7, 0, -9, -39, 39,
                   -8, -42, -5, -5, -50, -18, -37, -50],
        "degrading": [-50, -34, -50, -25, -50, -33, -36, -34, -50, -18, -50, -26, -50, 0, -26, -32, -50, -25, -31,
                      -19, -26, 25, -30, -12, -25, -50, -25, -13, -50, -27],
    },
}

R_EXPECTED = {
    "A": {
        "wilcoxon": {
            "improving": {"V": 79, "z": 2.3454691407469155, "p": {"two-sided": 0.019003151608767484, "greater": 0.0095015758043837419, "less": 0.99049842419561629}},
            "steady": {"V": 3.5, "z": -2.7902200962160997, "p": {"two-sided": 0.0052672221733122623, "greater": 0.99736638891334384, "less": 0.0026336110866561312}},
            "degrading": {"V": 10.5, "z": -2.0054543301971388, "p": {"two-sided": 0.044914498457506183, "greater": 0.97754275077124686, "less": 0.022457249228753091}},
        },
        "kruskal": {"H": 16.01930731940919, "df": 2, "p": 0.00033223976707897062},
        "pairwise": [
            {"a": "improving", "b": "steady", "W": 186.5, "z": 3.5683958604240447, "p": 0.0003591735597178463, "p_bonferroni": 0.001077520679153539},
            {"a": "improving", "b": "degrading", "W": 165, "z": 3.1188137684484531, "p": 0.0018158069107451493, "p_bonferroni": 0.0054474207322354482},
            {"a": "steady", "b": "degrading", "W": 70, "z": -1.0232748471170305, "p": 0.30617791286387797, "p_bonferroni": 0.9185337385916339},
        ],
    },
    "B": {
        "wilcoxon": {
            "improving": {"V": 33.5, "z": 1.3501761062508741, "p": {"two-sided": 0.17695950057654819, "greater": 0.088479750288274095, "less": 0.91152024971172585}},
            "steady": {"V": 3, "z": -1.9332490107204858, "p": {"two-sided": 0.0532055298115875, "greater": 0.97339723509420628, "less": 0.02660276490579375}},
            "degrading": {"V": 11, "z": -1.0265298051494733, "p": {"two-sided": 0.30464192203660978, "greater": 0.84767903898169505, "less": 0.15232096101830489}},
        },
        "kruskal": {"H": 6.5717731422483503, "df": 2, "p": 0.037407406061750234},
        "pairwise": [
            {"a": "improving", "b": "steady", "W": 103.5, "z": 2.377088621500135, "p": 0.017449895140459467, "p_bonferroni": 0.052349685421378397},
            {"a": "improving", "b": "degrading", "W": 112, "z": 1.9086370552216609, "p": 0.056308928281576548, "p_bonferroni": 0.16892678484472964},
            {"a": "steady", "b": "degrading", "W": 60.5, "z": -0.67422257515856965, "p": 0.50016981923426729, "p_bonferroni": 1},
        ],
    },
    "C": {
        "wilcoxon": {
            "improving": {"V": 39.5, "z": 2.0193071611160951, "p": {"two-sided": 0.043455304047793658, "greater": 0.021727652023896829, "less": 0.97827234797610318}},
            "steady": {"V": 4, "z": -1.702513061517497, "p": {"two-sided": 0.088659232082747258, "greater": 0.95567038395862636, "less": 0.044329616041373629}},
            "degrading": {"V": 11, "z": -1.3660019031079469, "p": {"two-sided": 0.17193836605810284, "greater": 0.91403081697094857, "less": 0.085969183029051419}},
        },
        "kruskal": {"H": 9.0884204235357693, "df": 2, "p": 0.010628563716807177},
        "pairwise": [
            {"a": "improving", "b": "steady", "W": 69, "z": 2.5874205412402618, "p": 0.0096697494992122827, "p_bonferroni": 0.02900924849763685},
            {"a": "improving", "b": "degrading", "W": 89, "z": 2.401234763418715, "p": 0.016339849833423147, "p_bonferroni": 0.04901954950026944},
            {"a": "steady", "b": "degrading", "W": 31.5, "z": -1.0390117682420417, "p": 0.29879926315894595, "p_bonferroni": 0.89639778947683779},
        ],
    },
    "D": {
        "wilcoxon": {
            "improving": {"V": 318, "z": 4.1866778133410261, "p": {"two-sided": 2.8306719023294378e-05, "greater": 1.4153359511647189e-05, "less": 0.9999858466404884}},
            "steady": {"V": 31.5, "z": -3.9069455024687065, "p": {"two-sided": 9.347022470613392e-05, "greater": 0.99995326488764691, "less": 4.673511235306696e-05}},
            "degrading": {"V": 7, "z": -4.5710940995909342, "p": {"two-sided": 4.8518433517501672e-06, "greater": 0.99999757407832413, "less": 2.4259216758750836e-06}},
        },
        "kruskal": {"H": 54.3084033474601, "df": 2, "p": 1.6109425495483027e-12},
        "pairwise": [
            {"a": "improving", "b": "steady", "W": 840.5, "z": 5.7805503460044934, "p": 7.4456651481407065e-09, "p_bonferroni": 2.2336995444422119e-08},
            {"a": "improving", "b": "degrading", "W": 876.5, "z": 6.322621152274154, "p": 2.5716325242013399e-10, "p_bonferroni": 7.7148975726040196e-10},
            {"a": "steady", "b": "degrading", "W": 663, "z": 3.1634425512778841, "p": 0.0015591512044019593, "p_bonferroni": 0.0046774536132058783},
        ],
    },
}

REL = 1e-12


def _close(actual, expected):
    return actual == pytest.approx(expected, rel=REL, abs=1e-15)


@pytest.mark.parametrize("name", sorted(SETS))
@pytest.mark.parametrize("condition", ["improving", "steady", "degrading"])
@pytest.mark.parametrize("alternative", ["two-sided", "greater", "less"])
def test_wilcoxon_matches_r(name, condition, alternative):
    x = SETS[name][condition]
    expected = R_EXPECTED[name]["wilcoxon"][condition]
    result = wilcoxon_signed_rank(x, alternative)
    assert result.statistic == expected["V"]
    assert _close(result.z, expected["z"])
    assert _close(result.pvalue, expected["p"][alternative])
    assert result.zeros == sum(1 for v in x if v == 0)
    assert result.n == len(x) - result.zeros
    assert result.alternative == alternative and result.computable


@pytest.mark.parametrize("name", sorted(SETS))
def test_kruskal_wallis_matches_r(name):
    groups = [SETS[name][c] for c in ("improving", "steady", "degrading")]
    expected = R_EXPECTED[name]["kruskal"]
    result = kruskal_wallis(groups)
    assert _close(result.statistic, expected["H"])
    assert result.df == expected["df"]
    assert _close(result.pvalue, expected["p"])
    assert result.n == sum(len(g) for g in groups)


@pytest.mark.parametrize("name", sorted(SETS))
def test_mann_whitney_and_bonferroni_match_r(name):
    expected = R_EXPECTED[name]["pairwise"]
    results = [mann_whitney(SETS[name][e["a"]], SETS[name][e["b"]]) for e in expected]
    for result, e in zip(results, expected):
        assert result.statistic == e["W"]
        assert result.n == result.n_a + result.n_b == len(SETS[name][e["a"]]) + len(SETS[name][e["b"]])
        assert _close(result.z, e["z"])
        assert _close(result.pvalue, e["p"])
    adjusted = bonferroni([r.pvalue for r in results])
    for p, e in zip(adjusted, expected):
        assert _close(p, e["p_bonferroni"])


def test_all_zero_sample_is_not_computable():
    # R: wilcox.test(c(0, 0, 0), exact = FALSE, correct = FALSE) gives V = 0, p-value = NA
    result = wilcoxon_signed_rank([0, 0, 0], "greater")
    assert not result.computable and result.reason == "no non-zero values"
    assert result.statistic == 0 and result.zeros == 3 and result.n == 0
    assert math.isnan(result.pvalue) and math.isnan(result.z)


def test_single_non_zero_value_matches_r():
    # R: wilcox.test(c(0, 5), exact = FALSE, correct = FALSE) gives V = 1, p-value = 0.3173
    result = wilcoxon_signed_rank([0, 5])
    assert result.statistic == 1 and result.n == 1
    assert result.pvalue == pytest.approx(0.31731050786291409, rel=REL)


def test_kruskal_all_tied_is_not_computable():
    # R: kruskal.test(list(c(1, 1), c(1, 1))) gives chi-squared = NaN, p-value = NA
    result = kruskal_wallis([[1, 1], [1, 1]])
    assert not result.computable and result.reason == "all values are tied"


def test_kruskal_needs_two_groups():
    result = kruskal_wallis([[1, 2, 3], []])
    assert not result.computable


def test_mann_whitney_all_tied_is_not_computable():
    result = mann_whitney([5, 5], [5])
    assert not result.computable and result.statistic == 1.0


def test_bonferroni_ignores_nan_like_r():
    # R: p.adjust(c(0.01, NA, 0.3), "bonferroni") gives 0.02 NA 0.60
    adjusted = bonferroni([0.01, math.nan, 0.3])
    assert adjusted[0] == pytest.approx(0.02) and math.isnan(adjusted[1])
    assert adjusted[2] == pytest.approx(0.6)
    assert bonferroni([0.5, 0.6]) == [1.0, 1.0]


def test_unknown_alternative_is_refused():
    with pytest.raises(ValueError, match="alternative"):
        wilcoxon_signed_rank([1, 2], "bigger")

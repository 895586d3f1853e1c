# Regenerates R_EXPECTED in tests/analysis/test_stats.py (R 4.2.2, Debian r-base-core):
#   Rscript tests/analysis/r_expected.R
# The data sets are the SETS of test_stats.py.
sets <- list(
  A = list(
    improving = c(24, 30, -10, 0, 50, 25, 24, -25, 10, 0, 35, 24, -5, 40, 15),
    steady    = c(-23.5, -30, 0, -25, -50, 10, -25, -10, -40, -25, 5, -15, 0, -35),
    degrading = c(-18, -20, 0, -25, 15, -18, -30, -5, 0, -10, -40, 20, -18)),
  B = list(
    improving = c(25, 25, 0, 0, 50, -25, 25, 0, 25, 50, -50, 25),
    steady    = c(-25, -25, 0, 0, 0, -50, 25, -25, -25, 0, -50),
    degrading = c(0, -25, 0, 25, -25, -25, 0, 0, 50, -50, -25, 0, -25)),
  C = list(
    improving = c(3.5, -3.5, 12.25, 0, 7, 7, -1, 0.5, 12.25, 20),
    steady    = c(-7, 7, -3.5, 0, -12.25, -20, -0.5, -7),
    degrading = c(-1, 1, -2, 2, -3, 0, -7, -7, 3.5, -12.25, 0)),
  D = list(
    improving = c(25, 40, -5, 33, 25, 3, 40, 12, 13, 0, 15, 0, 33, 22, 29, -1, 31, 27, 24, 36, 29, 17, -2, 25, 0, 36, 25, 0, 19, 0),
    steady    = c(-13, -2, -34, -5, -12, -17, -8, -12, -15, 0, -21, -18, -36, -50, -16, 3, -13, 7, 0, -9, -39, 39, -8, -42, -5, -5, -50, -18, -37, -50),
    degrading = c(-50, -34, -50, -25, -50, -33, -36, -34, -50, -18, -50, -26, -50, 0, -26, -32, -50, -25, -31, -19, -26, 25, -30, -12, -25, -50, -25, -13, -50, -27))
)
f <- function(v) sprintf("%.17g", v)
cat("R_EXPECTED = {\n")
for (s in names(sets)) {
  g <- sets[[s]]
  cat(sprintf('    "%s": {\n', s))
  cat('        "wilcoxon": {\n')
  for (cn in names(g)) {
    pl <- wilcox.test(g[[cn]], mu = 0, alternative = "less", exact = FALSE, correct = FALSE)$p.value
    pg <- wilcox.test(g[[cn]], mu = 0, alternative = "greater", exact = FALSE, correct = FALSE)$p.value
    zl <- if (pl < 0.5) qnorm(pl) else -qnorm(pg)
    cat(sprintf('            "%s": {"V": %s, "z": %s, "p": {', cn,
      f(wilcox.test(g[[cn]], mu = 0, exact = FALSE, correct = FALSE)$statistic), f(zl)))
    for (a in c("two.sided", "greater", "less")) {
      t <- wilcox.test(g[[cn]], mu = 0, alternative = a, exact = FALSE, correct = FALSE)
      cat(sprintf('"%s": %s, ', sub(".", "-", a, fixed = TRUE), f(t$p.value)))
    }
    cat('}},\n')
  }
  cat('        },\n')
  k <- kruskal.test(g)
  cat(sprintf('        "kruskal": {"H": %s, "df": %d, "p": %s},\n', f(k$statistic), as.integer(k$parameter), f(k$p.value)))
  pairs <- list(c("improving","steady"), c("improving","degrading"), c("steady","degrading"))
  ps <- sapply(pairs, function(pr) wilcox.test(g[[pr[1]]], g[[pr[2]]], exact = FALSE, correct = FALSE)$p.value)
  bf <- p.adjust(ps, "bonferroni")
  cat('        "pairwise": [\n')
  for (i in seq_along(pairs)) {
    pr <- pairs[[i]]
    t <- wilcox.test(g[[pr[1]]], g[[pr[2]]], exact = FALSE, correct = FALSE)
    pl <- wilcox.test(g[[pr[1]]], g[[pr[2]]], alternative = "less", exact = FALSE, correct = FALSE)$p.value
    pg <- wilcox.test(g[[pr[1]]], g[[pr[2]]], alternative = "greater", exact = FALSE, correct = FALSE)$p.value
    zl <- if (pl < 0.5) qnorm(pl) else -qnorm(pg)
    cat(sprintf('            {"a": "%s", "b": "%s", "W": %s, "z": %s, "p": %s, "p_bonferroni": %s},\n',
      pr[1], pr[2], f(t$statistic), f(zl), f(t$p.value), f(bf[i])))
  }
  cat('        ],\n    },\n')
}
cat("}\n")

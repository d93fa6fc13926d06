# tools/glm_golden.R -- R's own glm.fit(family = binomial()) and qr() on the cases written by
# tools/glm_cases.py, saved as tests/data/glm_golden.json. tests/test_rstats_golden.py compares
# the port (companion/core/rstats.py) with that file; it needs neither R nor this script.
#
# How to run (Rscript comes with Debian's r-base-core: apt-get install r-base-core):
#   make r-golden
# which is
#   .venv/bin/python tools/glm_cases.py _build/glm_cases.txt
#   Rscript tools/glm_golden.R _build/glm_cases.txt tests/data/glm_golden.json
#
# The committed file was written with (sessionInfo(), La_library(), extSoftVersion()["BLAS"]):
#   R version 4.2.2 Patched (2022-11-10 r83330), Platform: x86_64-pc-linux-gnu (64-bit),
#   Running under: Debian GNU/Linux 12 (bookworm), Debian's r-base-core 4.2.2.20221110-2
#   BLAS:   /usr/lib/x86_64-linux-gnu/blas/libblas.so.3.11.0      (Debian's reference BLAS 3.11)
#   LAPACK: /usr/lib/x86_64-linux-gnu/lapack/liblapack.so.3.11.0  (La_version() 3.11.0)
# The file's "r" entry records the same for whatever run wrote it.
#
# What is recorded, per glm case: glm.fit(X, y, family = binomial()) with R's default control
# (glm.control(): epsilon 1e-8, maxit 25) -> coefficients (NA where aliased), rank, pivot, iter,
# converged, boundary, deviance. And, to say how clear of their tolerances R's decisions were:
# - the deviance after every iteration: the same fit stopped by maxit = 1, 2, ..., iter
#   (glm.fit's path does not depend on maxit), so the test can recompute R's stopping criterion
#   |dev - devold| / (|dev| + 0.1) at each iteration and compare it with epsilon;
# - at every iteration, dqrdc2's test of each column (norm of its part orthogonal to the columns
#   kept before it, over its own norm, against tol = min(1e-7, epsilon / 1000) = 1e-11) redone
#   accurately (LAPACK's Householder QR of the kept columns), on the weighted design of that
#   iteration (X * sqrt(fit$weights)); with the rounding noise such a ratio can carry,
#   eps * (|a| + sum_i |b_i| |a_i|) / |a| for a column a with coefficients b on the kept a_i.
# Per qr case: qr(X, tol = 1e-11) (dqrdc2 alone) -> rank, pivot, qraux, qr, and the same tests.

QR_TOL <- 1e-11                         # glm.fit: min(1e-7, control$epsilon / 1000)
EPS <- .Machine$double.eps

# ---------------------------------------------------------------------------- reading cases
read_cases <- function(path) {
  lines <- readLines(path)
  lines <- lines[nzchar(lines) & !startsWith(lines, "#")]
  designs <- list(); qrs <- list(); cases <- list()
  i <- 1L
  while (i <= length(lines)) {
    f <- strsplit(lines[i], " ", fixed = TRUE)[[1]]
    if (f[1] %in% c("design", "qr")) {
      n <- as.integer(f[3]); p <- as.integer(f[4])
      v <- as.numeric(unlist(strsplit(lines[i + seq_len(n)], " ", fixed = TRUE)))
      stopifnot(length(v) == n * p, all(is.finite(v)))
      X <- matrix(v, n, p, byrow = TRUE)
      if (f[1] == "design") designs[[f[2]]] <- X else qrs[[f[2]]] <- X
      i <- i + 1L + n
    } else if (f[1] == "case") {
      y <- as.numeric(strsplit(lines[i + 1L], " ", fixed = TRUE)[[1]])
      cases[[length(cases) + 1L]] <- list(name = f[2], kind = f[3], design = f[4],
                                          label = f[5], y = y)
      i <- i + 2L
    } else stop("cannot read line: ", lines[i])
  }
  list(designs = designs, qrs = qrs, cases = cases)
}

# ---------------------------------------------------------------------------- JSON, by hand
jnum <- function(x) { s <- sprintf("%.17g", as.double(x)); s[is.na(x)] <- "null"; s }
jarr <- function(x) paste0("[", paste(jnum(x), collapse = ","), "]")
jint <- function(x) paste0("[", paste(as.integer(x), collapse = ","), "]")
jmat <- function(X) paste0("[", paste(vapply(seq_len(nrow(X)), function(i) jarr(X[i, ]), ""),
                                      collapse = ","), "]")
jstr <- function(s) paste0("\"", gsub("\"", "\\\\\"", s), "\"")
jbool <- function(b) if (isTRUE(b)) "true" else "false"
jobj <- function(kv) paste0("{", paste(paste0(jstr(names(kv)), ":", unlist(kv)),
                                       collapse = ","), "}")
jnull <- function(x) if (length(x) == 0) "null" else jnum(x)

# ------------------------------------------------------------- dqrdc2's tests, recomputed
# dqrdc2 tests columns left to right: a column whose norm, after removing the columns kept
# before it, is below tol times its own norm is cycled to the end (and never tested again);
# only the first min(n, p) positions are tested; rank = min(columns not cycled, n).
dqrdc2_tests <- function(A, tol = QR_TOL) {
  n <- nrow(A); p <- ncol(A)
  ord <- seq_len(p); k <- p; lup <- min(n, p)
  norms <- sqrt(colSums(A^2))
  kept_ratio <- kept_noise <- cycled_ratio <- numeric(0)
  l <- 1L
  while (l <= lup && l <= k) {
    j <- ord[l]
    prev <- ord[seq_len(l - 1L)]
    if (norms[j] == 0) {                  # stays exactly zero: qraux 0 < 1 * tol
      ratio <- 0; noise <- 0
    } else if (l == 1L) {
      ratio <- 1; noise <- EPS
    } else {
      q <- qr(A[, prev, drop = FALSE], LAPACK = TRUE)
      qty <- qr.qty(q, A[, j])
      ratio <- sqrt(sum(qty[-seq_len(l - 1L)]^2)) / norms[j]
      b <- qr.coef(q, A[, j])
      noise <- EPS * (norms[j] + sum(abs(b) * norms[prev])) / norms[j]
    }
    if (ratio < tol) {
      ord <- c(ord[-l], j); k <- k - 1L
      cycled_ratio <- c(cycled_ratio, ratio)
    } else {
      kept_ratio <- c(kept_ratio, ratio); kept_noise <- c(kept_noise, ratio / noise)
      l <- l + 1L
    }
  }
  list(rank = min(k, n), pivot = ord, kept_ratio = kept_ratio, kept_noise = kept_noise,
       cycled_ratio = cycled_ratio)
}

# summary over several calls of dqrdc2_tests: the tightest of each
margins <- function(tests, agree) {
  kr <- unlist(lapply(tests, `[[`, "kept_ratio"))
  kn <- unlist(lapply(tests, `[[`, "kept_noise"))
  cr <- unlist(lapply(tests, `[[`, "cycled_ratio"))
  c(kept_min_ratio = jnull(if (length(kr)) min(kr)),
    kept_min_over_noise = jnull(if (length(kn)) min(kn)),
    cycled_max_ratio = jnull(if (length(cr)) max(cr)),
    tests_agree = jbool(agree))
}

# ------------------------------------------------------------------------------- the fits
fit_case <- function(X, y) {
  fam <- binomial()
  fit <- suppressWarnings(glm.fit(X, y, family = fam))
  mustart <- (y + 0.5) / 2                 # binomial()$initialize with unit weights
  dev0 <- sum(fam$dev.resids(y, fam$linkinv(fam$linkfun(mustart)), rep(1, length(y))))
  devs <- numeric(fit$iter)
  tests <- vector("list", fit$iter)
  agree <- TRUE
  for (k in seq_len(fit$iter)) {
    fk <- if (k == fit$iter) fit else
      suppressWarnings(glm.fit(X, y, family = fam, control = glm.control(maxit = k)))
    devs[k] <- fk$deviance
    good <- fk$weights > 0
    A <- X[good, , drop = FALSE] * sqrt(fk$weights[good])
    tests[[k]] <- dqrdc2_tests(A)
    agree <- agree && tests[[k]]$rank == fk$rank && all(tests[[k]]$pivot == fk$qr$pivot)
  }
  c(coefficients = jarr(unname(fit$coefficients)), rank = as.character(fit$rank),
    pivot = jint(fit$qr$pivot), iter = as.character(fit$iter),
    converged = jbool(fit$converged), boundary = jbool(fit$boundary),
    deviance = jnum(fit$deviance), deviance_history = jarr(c(dev0, devs)),
    margins(tests, agree))
}

main <- function(args) {
  if (length(args) != 2) stop("usage: Rscript tools/glm_golden.R CASES.txt OUT.json")
  cs <- read_cases(args[1])
  si <- sessionInfo()
  r <- c(version = jstr(R.version.string), platform = jstr(R.version$platform),
         running = jstr(si$running), blas = jstr(unname(extSoftVersion()["BLAS"])),
         lapack = jstr(La_library()), lapack_version = jstr(La_version()))
  control <- c(epsilon = jnum(glm.control()$epsilon), maxit = as.character(glm.control()$maxit),
               qr_tol = jnum(QR_TOL))
  designs <- vapply(cs$designs, jmat, "")
  glm <- vapply(cs$cases, function(cc) {
    X <- cs$designs[[cc$design]]
    stopifnot(length(cc$y) == nrow(X))
    jobj(c(name = jstr(cc$name), kind = jstr(cc$kind), design = jstr(cc$design),
           label = if (cc$label == "NA") "null" else cc$label, y = jint(cc$y),
           fit_case(X, cc$y)))
  }, "")
  qrs <- vapply(names(cs$qrs), function(nm) {
    X <- cs$qrs[[nm]]
    q <- qr(X, tol = QR_TOL)
    t <- dqrdc2_tests(X)
    jobj(c(name = jstr(nm), X = jmat(X), rank = as.character(q$rank), pivot = jint(q$pivot),
           qraux = jarr(q$qraux), qr = jmat(q$qr),
           margins(list(t), t$rank == q$rank && all(t$pivot == q$pivot))))
  }, "")
  out <- paste0("{", jstr("r"), ":", jobj(r), ",\n", jstr("control"), ":", jobj(control), ",\n",
                jstr("designs"), ":{\n",
                paste(paste0(jstr(names(designs)), ":", designs), collapse = ",\n"), "},\n",
                jstr("glm"), ":[\n", paste(glm, collapse = ",\n"), "],\n",
                jstr("qr"), ":[\n", paste(qrs, collapse = ",\n"), "]}\n")
  writeLines(out, args[2], sep = "")
  cat(sprintf("%s: %d designs, %d glm cases, %d qr cases (%s; BLAS %s)\n", args[2],
              length(designs), length(glm), length(qrs), R.version.string,
              extSoftVersion()["BLAS"]))
}

main(commandArgs(trailingOnly = TRUE))

# Two commands do all the set-up on a fresh machine with only python3:
#   make test    create .venv if missing, install, run the test suite (slow checks excluded)
#   make report  create .venv if missing, install, regenerate report/out/ and the README's numbers
# and one more for the long checks and the benchmarks (it makes the peers' venv first and replaces
# the committed results in report/out/bench: `vacfrac bench ... --force`):
#   make bench
# The peers of `vacfrac bench peers` (LAMMPS, JAX-MD) live in their own venv, made by
#   make peers
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp
PEERS_VENV  := .venv-peers
PEERS_STAMP := $(PEERS_VENV)/.installed-stamp
PYTEST := $(BIN)/python -m pytest theory sim validation report tests

.PHONY: test report bench bench-sizes venv peers clean sizes studies screenshots readme

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e '.[test]'
	touch $(STAMP)

venv: $(STAMP)

$(PEERS_STAMP): pyproject.toml
	test -x $(PEERS_VENV)/bin/python || $(PYTHON) -m venv $(PEERS_VENV)
	$(PEERS_VENV)/bin/python -m pip install -q --upgrade pip
	$(PEERS_VENV)/bin/python -m pip install -q -e '.[peers]'
	touch $(PEERS_STAMP)

peers: $(PEERS_STAMP)

test: $(STAMP)
	$(PYTEST) -q -m "not slow"

report: $(STAMP)
	$(BIN)/vacfrac report
	$(BIN)/python -m report.readme

# The README's generated blocks (its speed table) from report/out/bench/*.json
readme: $(STAMP)
	$(BIN)/python -m report.readme

# Each HTML page of report/out rendered to runs/screenshots/<page>.png by headless Chromium, as a
# reader without network sees it (Debian: apt-get install chromium-headless-shell). Without a
# Chromium on PATH it says so and exits 2; not part of `make test`.
screenshots: $(STAMP)
	$(BIN)/python -m report.screenshots report/out runs/screenshots

bench: $(STAMP) $(PEERS_STAMP)
	$(PYTEST) -q -m slow
	$(BIN)/vacfrac bench all --force
	$(BIN)/vacfrac bench checkpoint --force

# The peers at their best at the larger sizes of the comparison (after `make peers`): m = 100,
# 0-3 % (~20 min on 2 cores) and m = 317, 0-1 %, LAMMPS only, each sweep timed once (1-2.5 h: a
# LAMMPS FIRE sweep there takes 7-11 min, and a setting stops at 1500 s); then peers-sizes.json beside
# peers.json (m = 20, from `make bench`). JAX-MD finished m = 100 only at dt_start 0.5, 2.6x slower
# than LAMMPS FIRE dt 0.1, and is left out at m = 317. Last, costs.json: where the suite's sweep
# spends its time at the three sizes, beside the peers' cost per force evaluation (~5 min); then
# slide.json: the same sweeps with fire_through against Newton alone, the fastest peer setting
# timed again in the same run (~22 min, m = 317 most of it).
bench-sizes: $(STAMP) $(PEERS_STAMP)
	$(BIN)/vacfrac bench peers --m 100 --strain-max 0.03 --repeat 1 --budget 120 --force
	$(BIN)/vacfrac bench peers --m 317 --strain-max 0.01 --peers lammps --repeat 0 --budget 1500 --force
	$(BIN)/vacfrac bench sizes --force
	$(BIN)/vacfrac bench costs --force
	$(BIN)/vacfrac bench slide --force

# The size law's scans (validation.scans.size_law reads their tables from scans/results): one worker
# process; ~10 min on 2 cores for m <= 80, the large boxes longer (see scans/sizes-large.toml;
# m = 317, scans/sizes-317.toml: 15 min)
sizes: $(STAMP)
	$(BIN)/vacfrac sweep scans/sizes.toml --workers 1 --out scans/results
	$(BIN)/vacfrac sweep scans/sizes-large.toml --workers 1 --out scans/results
	$(BIN)/vacfrac sweep scans/sizes-317.toml --workers 1 --out scans/results
	$(BIN)/python -c "from validation.scans.size_claims import write_size_law; write_size_law('scans/results')"

# The layering studies (validation.layering.studies: box scale, hysteresis, failure sites, split
# glide, rigidity, glide angles, sectors, passing range) rerun into scans/results, replacing the
# committed files (2.5 CPU minutes, ~10 min on 2 busy cores); box-scale and passing-range read
# the scan tables there (scans/heights, widths, aspect, vacancy-count: `vacfrac sweep
# scans/NAME.toml --out scans/results`).
studies: $(STAMP)
	$(BIN)/vacfrac studies --force

clean:
	rm -rf $(VENV) $(PEERS_VENV) .pytest_cache .hypothesis

# bearingtrade -- every target installs what it needs into .venv first.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: install run test browser plots report bench readme docs clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

install: $(STAMP)

run: $(STAMP)
	$(VENV)/bin/bearingtrade torque configs/hinge.toml

test: $(STAMP) browser
	$(PY) -m pytest -q -rs

# headless Chromium for the report's browser test (tests/test_report_browser.py): installed when missing and we
# are root with apt-get; otherwise (or if the install fails) that test is skipped, and says so in the summary
browser:
	@if [ ! -x /usr/bin/chromium ] || [ ! -x /usr/bin/chromedriver ]; then \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	    echo "installing chromium and chromium-driver for the report's browser test"; \
	    (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium chromium-driver \
	      >/dev/null) || echo "could not install chromium: the report's browser test will be skipped"; \
	  else \
	    echo "no chromium/chromium-driver (and not root with apt-get): the report's browser test will be skipped"; \
	  fi; \
	fi

# the design-review report (HTML, Markdown, JSON) on the default joint, the example data and rig trace
report: $(STAMP)
	$(VENV)/bin/bearingtrade report configs/hinge.toml --data examples/hinge_synthetic.csv \
	  --trace examples/rig_trace.csv --sigma 2% -o report --force

plots: $(STAMP)
	mkdir -p plots
	$(VENV)/bin/bearingtrade sweep-angle configs/hinge.toml --preload-scale 0.5,1,2 --png plots/sweep_angle.png --csv plots/sweep_angle.csv
	$(VENV)/bin/bearingtrade sweep-preload configs/hinge.toml --from 20 --to 440 --steps 45 --png plots/sweep_preload.png --csv plots/sweep_preload.csv
	$(VENV)/bin/bearingtrade map configs/hinge.toml --beta 5:45:161 --preload 20:440:85 --png plots/map.png --csv plots/map.csv
	$(VENV)/bin/bearingtrade map examples/hinge_design.toml --png plots/design_map.png --csv plots/design_map.csv
	$(VENV)/bin/bearingtrade compare configs/hinge.toml examples/hinge_synthetic.csv --sigma 2% --png plots/compare.png --csv plots/compare.csv
	$(VENV)/bin/bearingtrade diagnose configs/hinge.toml examples/hinge_synthetic.csv --sigma 2% --png plots/diagnose.png
	$(VENV)/bin/bearingtrade loop configs/hinge.toml examples/rig_trace.csv --png plots/loop.png --csv plots/loop.csv
	$(VENV)/bin/bearingtrade uncertainty configs/hinge_deploy.toml --png plots/uncertainty.png
	$(VENV)/bin/bearingtrade sensitivity configs/hinge_deploy.toml --png plots/sensitivity.png
	$(VENV)/bin/bearingtrade margin configs/hinge_deploy.toml --require --png plots/margin.png

bench: $(STAMP)
	$(PY) benchmarks/bench.py

# rerun every command the README and docs/ pages show and write its output (and pictures) back
readme docs: $(STAMP)
	$(PY) docs/readme_outputs.py

clean:
	rm -rf $(VENV) plots report build *.egg-info

# ballast — the two Quick start commands are `make demo` and `make test`.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
PIP    := $(BIN)/python -m pip install --quiet --disable-pip-version-check

.PHONY: demo test lint figures readme bench docs clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)

$(VENV)/.installed: pyproject.toml | $(BIN)/python
	$(PIP) -e '.[sim,test,urdf,fastest,sweep,report,browser-test,ros,ros2,docs]'
	touch $@

demo: $(VENV)/.installed
	$(BIN)/ballast scenarios
	$(BIN)/ballast verify paper --out runs/paper
	$(BIN)/ballast report runs/paper
	$(BIN)/ballast verify emergency-stop --out runs/emergency-stop
	$(BIN)/ballast report runs/emergency-stop
	$(BIN)/ballast verify emergency-stop --push-accel 1.5 --out runs/emergency-stop-push
	$(BIN)/ballast report runs/emergency-stop-push
	$(BIN)/ballast verify bend --out runs/bend
	$(BIN)/ballast report runs/bend
	$(BIN)/ballast plan paper-urdf --out runs/paper-urdf --report
	$(BIN)/ballast verify tiago-estop --out runs/tiago-estop
	$(BIN)/ballast report runs/tiago-estop
	$(BIN)/ballast export runs/tiago-estop
	$(BIN)/ballast verify tray --out runs/tray
	$(BIN)/ballast report runs/tray
	$(BIN)/ballast plan tiago-tray --out runs/tiago-tray --report
	$(BIN)/ballast verify paper-fast --out runs/paper-fast
	$(BIN)/ballast report runs/paper-fast
	$(BIN)/ballast verify paper-push --out runs/paper-push
	$(BIN)/ballast report runs/paper-push
	$(BIN)/ballast verify tray-carry --out runs/tray-carry
	$(BIN)/ballast report runs/tray-carry
	$(BIN)/ballast verify tiago-push --out runs/tiago-push
	$(BIN)/ballast report runs/tiago-push
	# e-stops: the frozen arm tips at most trigger times, the reactive arm at none (exit 0)
	$(BIN)/ballast estop paper-estop --find-decel --out runs/paper-estop/estop
	$(BIN)/ballast report runs/paper-estop/estop
	$(BIN)/ballast verify paper-estop --out runs/paper-estop/estop-worst --estop \
	  $$($(BIN)/python -c "import json; print(json.load(open('runs/paper-estop/estop/estop.json'))['responses']['reactive']['worst_trigger'])")
	$(BIN)/ballast report runs/paper-estop/estop-worst
	# a drive recorded as a ROS 2 bag (MCAP), planned
	$(BIN)/ballast verify lane-change-bag --out runs/lane-change-bag
	$(BIN)/ballast report runs/lane-change-bag
	$(BIN)/ballast sweep paper-envelope --out runs/paper-envelope
	$(BIN)/ballast report runs/paper-envelope
	# terrain (docs: guide/terrain): down a ramp, up one and across it, the slope × braking envelope
	$(BIN)/ballast verify ramp-brake --out runs/ramp-brake
	$(BIN)/ballast report runs/ramp-brake
	$(BIN)/ballast verify tiago-ramp --out runs/tiago-ramp
	$(BIN)/ballast report runs/tiago-ramp
	$(BIN)/ballast sweep ramp-envelope --out runs/ramp-envelope
	$(BIN)/ballast plan dock-plate --out runs/dock-plate --report
	# collisions (docs: guide/collisions): TIAGo's arm swinging into its torso, and beside a rack on its
	# vehicle, unconstrained and keeping the margin (MuJoCo counts the pairs within it); a
	# level-3 carry past a shelf
	$(BIN)/ballast verify tiago-torso-free --out runs/tiago-torso-free
	$(BIN)/ballast verify tiago-torso --out runs/tiago-torso
	$(BIN)/ballast report runs/tiago-torso
	$(BIN)/ballast verify tiago-rack-free --out runs/tiago-rack-free
	$(BIN)/ballast verify tiago-rack --out runs/tiago-rack
	$(BIN)/ballast report runs/tiago-rack
	$(BIN)/python docs/collision_figure.py --runs runs
	$(BIN)/ballast verify tray-shelf --out runs/tray-shelf
	$(BIN)/ballast report runs/tray-shelf
	# online (docs: guide/online): the drive known a horizon ahead; the late brake with MuJoCo the plant
	$(BIN)/ballast online paper-online --out runs/paper-online
	$(BIN)/ballast report runs/paper-online
	$(BIN)/ballast online late-brake --verify --out runs/late-brake
	$(BIN)/ballast report runs/late-brake
	$(BIN)/ballast online tiago-online --out runs/tiago-online
	$(BIN)/ballast report runs/tiago-online
	# ROS 2 (docs: guide/node): ballast node in the loop of a simulated robot (MuJoCo), then the bag
	$(BIN)/python tools/closed_loop.py late-brake --out runs/late-brake-node
	$(BIN)/python tools/closed_loop.py late-brake --estop-at 2.0 --out runs/late-brake-node-estop
	# the README's online table and figure: three drives, H = 0.4 to the whole drive
	$(BIN)/python docs/online_study.py --out runs/online-study
	# two runs on one page: the paper's braking without and with a push
	$(BIN)/ballast report runs/paper runs/paper-push

test: $(VENV)/.installed
	$(BIN)/python -m pytest

lint: $(VENV)/.installed
	$(PIP) ruff
	$(BIN)/ruff check src tests benchmarks

# Benchmarks (not part of make test): writes benchmarks/results.{json,md}, the tables of
# docs/explanation/benchmarks.md and docs/figures/time_vs_n.png.
bench: $(VENV)/.installed
	$(PIP) -e '.[sim,test,urdf,fastest,sweep,report,browser-test,ros,ros2,bench]'
	$(BIN)/python benchmarks/run.py

# The run-produced numbers of README.md and docs/**/*.md, read again from the runs of
# `make demo` (and the bench's results); `make bench` writes its own block.
readme: $(VENV)/.installed
	$(BIN)/python docs/readme_numbers.py

# Regenerate the figures of the docs pages (committed under docs/figures) and their numbers.
figures: demo readme
	mkdir -p docs/figures
	cp runs/paper/figures/vehicle_motion.png runs/paper/figures/zmp_path.png \
	  runs/paper/figures/zmp_time.png runs/paper/figures/endpoint.png \
	  runs/paper/figures/world_path.png docs/figures/
	cp runs/emergency-stop/figures/zmp_path.png docs/figures/emergency_stop_zmp_path.png
	cp runs/emergency-stop/figures/zmp_time.png docs/figures/emergency_stop_zmp_time.png
	cp runs/emergency-stop/figures/verify.png docs/figures/emergency_stop_verify.png
	cp runs/bend/figures/world_path.png docs/figures/bend_world_path.png
	cp runs/bend/figures/zmp_path.png docs/figures/bend_zmp_path.png
	cp runs/tiago-estop/figures/zmp_path.png docs/figures/tiago_estop_zmp_path.png
	cp runs/tiago-estop/figures/zmp_time.png docs/figures/tiago_estop_zmp_time.png
	cp runs/tiago-estop/figures/verify.png docs/figures/tiago_estop_verify.png
	cp runs/tray/figures/zmp_time.png docs/figures/tray_zmp_time.png
	cp runs/tray/figures/task.png docs/figures/tray_task.png
	cp runs/tray/figures/endpoint.png docs/figures/tray_endpoint.png
	cp runs/paper-fast/figures/speed.png docs/figures/paper_fast_speed.png
	cp runs/paper-envelope/figures/envelope.png docs/figures/paper_envelope.png
	cp runs/ramp-envelope/figures/envelope.png docs/figures/ramp_envelope.png
	cp runs/ramp-brake/figures/verify.png docs/figures/ramp_brake_verify.png
	cp runs/tiago-torso/figures/clearance_before_after.png docs/figures/tiago_clearance.png
	cp runs/paper-push/figures/zmp_time.png docs/figures/paper_push_zmp_time.png
	cp runs/tray-carry/figures/carry.png docs/figures/tray_carry.png
	cp runs/tiago-push/figures/carry.png docs/figures/tiago_push.png
	cp runs/tiago-push/figures/verify.png docs/figures/tiago_push_verify.png
	cp runs/paper-estop/estop/figures/estop.png docs/figures/paper_estop.png
	cp runs/paper-estop/estop-worst/figures/verify.png docs/figures/paper_estop_verify.png
	cp runs/tiago-estop/figures/limits.png docs/figures/tiago_estop_limits.png
	cp runs/online-study/figures/min_degree_vs_horizon.png docs/figures/online_horizon.png
	cp runs/late-brake/figures/online.png docs/figures/late_brake_online.png
	$(BIN)/python docs/screenshot_report.py runs/tiago-estop/report.html \
	  docs/figures/report_tiago_estop.png

# The documentation site (the 'docs' extra, installed with the others): offline, warnings as
# errors, the tutorials executed, into docs/_build/html.
docs: $(VENV)/.installed
	MPLBACKEND=Agg $(BIN)/python -m sphinx -W --keep-going -q -b html docs docs/_build/html
	@echo "the site: docs/_build/html/index.html"

clean:
	rm -rf $(VENV) runs docs/_build docs/auto_tutorials docs/reference/_generated
